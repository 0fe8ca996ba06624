std_msgs/Header header
float32 left
float32 right
