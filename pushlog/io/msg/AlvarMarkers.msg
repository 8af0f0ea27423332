# ar_track_alvar_msgs/msg/AlvarMarkers (ROS 1), on /ar_pose_marker
std_msgs/Header header
ar_track_alvar_msgs/AlvarMarker[] markers
