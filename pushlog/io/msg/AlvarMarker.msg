# ar_track_alvar_msgs/msg/AlvarMarker (ROS 1), as published by ar_track_alvar
std_msgs/Header header
uint32 id
uint32 confidence
geometry_msgs/PoseStamped pose
