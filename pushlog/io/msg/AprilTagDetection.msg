# apriltag_msgs/msg/AprilTagDetection (ROS 2, apriltag_ros): the tag's pose is on /tf as
# camera frame -> "<family>:<id>"
string family
int32 id
int32 hamming
float32 goodness
float32 decision_margin
apriltag_msgs/Point centre
apriltag_msgs/Point[4] corners
float64[9] homography
