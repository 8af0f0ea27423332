# A lab's ROS 2 robot with a depth camera: nav2 AMCL (map -> odom -> base_link on /tf,
# /amcl_pose) and the camera's sensor_msgs/PointCloud2 (e.g. realsense2_camera with
# pointcloud.enable, decimation 8) in its optical frame, on the robot's mast.
#
#   .venv/bin/pushlog run pipelines/real-ros2-depth.yaml
#
# Here the recorder stands in for the robot (`record --sensing depth --format mcap` logs
# what such a robot logs, plus the ground truth on /ground_truth/*); point the ingest stage
# at your own ROS 2 bags (directories) or MCAP files instead. The same file is the topic
# map (`topics:` below): pushlog ingest 'lab_bags/*.mcap' --pipeline pipelines/real-ros2-depth.yaml
#
# Each cloud is moved into the map frame through tf at its stamp, the floor (below min_z)
# and the robot's own footprint are cut, and the object's mesh is registered with open3d
# (FPFH + RANSAC and ICP starts when there is no recent fix, point-to-plane ICP from the
# last fix otherwise); fits failing the fitness / RMSE / free-space checks give no pose.
topics:
  frame: map
  robot: {tf: [map, base_link]}           # composed through odom, as tf does
  object:
    name: chair
    cloud:
      topic: /camera/depth/points          # realsense2_camera: /camera/camera/depth/color/points
      model: ../objects/chair.ply # the object's mesh: metres, object frame, z up from the floor
      min_z: 0.12                          # m: below is floor (and the casters, which swivel)
      crop_radius: 0.8                     # m around the last fix
      min_fitness: 0.9
      max_rmse: 0.02
      # robot_footprint: [[0.39, 0.21], ...]   # base_link outline to cut (default: the log's metadata)
  tracker: {max_gap_s: 1.5, gate_p: 0.001}  # clouds come at 3 Hz: one unfit cloud is a 0.67 s gap
  command: {topic: /cmd_vel}
  events: {topic: /pushlog/events}         # optional: without it pushes are segmented from the data
stages:
  - name: record
    run: [record, --object, chair, --configs, "7", --trials, "8", --sensing, depth, --format, mcap, --out, "{out}"]
    out: pushlog-real-depth/chair_depth.mcap
  - name: ingest
    deps: [pushlog-real-depth/chair_depth.mcap, pipelines/real-ros2-depth.yaml]
    run: [ingest, pushlog-real-depth/chair_depth.mcap, --pipeline, pipelines/real-ros2-depth.yaml, --out, "{out}"]
    out: pushlog-real-depth/trials
  - name: build-library
    deps: [pushlog-real-depth/trials]
    run: [build-library, pushlog-real-depth/trials, --out, "{out}"]
    out: pushlog-real-depth/libs/chair
  - name: plan
    deps: [pushlog-real-depth/libs/chair, datasets/maps/cluttered_room.yaml]
    run: [plan, --library, pushlog-real-depth/libs/chair, --map, datasets/maps/cluttered_room.yaml, --start, "4.5", "5.2", "0", --goal, "8.5", "4.8", "0", --tries, "8", --out, "{out}"]
    out: pushlog-real-depth/plan.mcap
  - name: execute
    deps: [pushlog-real-depth/plan.mcap]
    run: [execute, pushlog-real-depth/plan.mcap, --sensing, depth, --out, "{out}"]
    out: pushlog-real-depth/run.mcap
    ok_codes: [0, 8]
