# pushlog_msgs/msg/PlanStep: one push of a plan (on /pushlog/plan), enough to execute it.
# Poses are geometry_msgs/Pose2D so that every field plots in Foxglove as it is
# (/pushlog/plan.expected.x, /pushlog/plan.object_keyframes[:].theta).
std_msgs/Header header              # frame_id: map
uint32 index                        # step number, from 0
int32 sequence_id                   # the library sequence replayed
geometry_msgs/Pose2D start          # object rest pose X before the push (in map)
geometry_msgs/Pose2D expected       # expected final pose X ⊕ μ
float64[9] covariance               # its covariance J Σ Jᵀ in map, row-major over (x, y, theta)
float64[3] sigma                    # √ of its diagonal: σx, σy (m), σθ (rad), to plot per step
geometry_msgs/Pose2D robot_start    # push start pose of the robot X ⊕ ℘R₁
geometry_msgs/Pose2D[] approach     # robot path to robot_start
float64 command_rate_hz             # rate of the commands
geometry_msgs/Twist[] commands      # the robot's body-frame commands: linear.x, linear.y, angular.z
float64[] keyframe_times            # s after the push starts, one per keyframe
geometry_msgs/Pose2D[] object_keyframes  # ℘O at the keyframes, in S (the object's start frame)
geometry_msgs/Pose2D[] robot_keyframes   # ℘O ⊕ ℘R at the keyframes: the robot in S
