# apriltag_msgs/msg/AprilTagDetectionArray (ROS 2), on /apriltag/detections
std_msgs/Header header
apriltag_msgs/AprilTagDetection[] detections
