string[] joint_name
string[] module_name
