string joint_name
string start_item_name
uint16 data_length
uint8[] data
