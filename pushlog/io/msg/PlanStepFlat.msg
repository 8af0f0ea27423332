# pushlog_msgs/msg/PlanStep as pushlog 0.1 wrote it before the steps held Pose2D fields: read
# only, for plans written then (their MCAP schema names no geometry_msgs/Pose2D).
std_msgs/Header header              # frame_id: map
uint32 index                        # step number, from 0
int32 sequence_id                   # the library sequence replayed
float64[3] start                    # object rest pose X before the push (x, y, theta in map)
float64[3] expected                 # expected final pose X ⊕ μ
float64[9] covariance               # its covariance J Σ Jᵀ in map, row-major over (x, y, theta)
float64[3] sigma                    # √ of its diagonal: σx, σy (m), σθ (rad), to plot per step
float64[3] robot_start              # push start pose of the robot X ⊕ ℘R₁
float64[] approach                  # robot path to robot_start: (x, y, theta) triples
float64 command_rate_hz             # rate of the commands
float64[] commands                  # (vx, vy, omega) triples, the robot's body-frame commands
float64[] object_keyframes          # ℘O at the keyframes, (x, y, theta) triples, in S
float64[] robot_keyframes           # ℘O ⊕ ℘R at the keyframes: the robot in S
