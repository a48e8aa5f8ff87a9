string item_name
string[] joint_name
uint32[] value
