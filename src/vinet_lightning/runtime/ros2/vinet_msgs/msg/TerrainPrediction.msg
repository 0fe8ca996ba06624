std_msgs/Header header
string terrain
int32 class_index
float32 confidence
string[] class_names
float32[] probabilities
