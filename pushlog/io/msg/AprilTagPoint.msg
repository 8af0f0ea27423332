# apriltag_msgs/msg/Point (ROS 2): a pixel position
float64 x
float64 y
