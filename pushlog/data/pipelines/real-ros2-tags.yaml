# A lab's ROS 2 robot: nav2 AMCL (map -> odom -> base_link on /tf, /amcl_pose) and
# apriltag_ros on the robot's camera (camera_optical -> tag36h11:<id> on /tf, /apriltag/detections).
#
#   .venv/bin/pushlog run pipelines/real-ros2-tags.yaml
#
# Here the recorder stands in for the robot (`record --sensing tags --format mcap` logs what
# such a robot logs, plus the ground truth on /ground_truth/*); point the ingest stage at
# your own ROS 2 bags (directories) or MCAP files instead (a directory or a quoted glob). The same file is the topic map
# (`topics:` below): pushlog ingest 'lab_bags/*.mcap' --pipeline pipelines/real-ros2-tags.yaml
topics:
  frame: map
  robot: {tf: [map, base_link]}           # composed through odom, as tf does
  object:
    name: chair
    tags:
      frame_prefix: "tag36h11:"            # apriltag_ros names the tag frames <family>:<id>
      layout: ../objects/chair.yaml   # tags: [{id, xyz, rpy}] of the tag frames on the chair
  tracker: {max_gap_s: 1.0, gate_p: 0.001}
  command: {topic: /cmd_vel}
  events: {topic: /pushlog/events}         # optional: without it pushes are segmented from the data
stages:
  - name: record
    run: [record, --object, chair, --configs, "7", --trials, "8", --sensing, tags, --format, mcap, --out, "{out}"]
    out: pushlog-real2/chair_tags.mcap
  - name: ingest
    deps: [pushlog-real2/chair_tags.mcap, pipelines/real-ros2-tags.yaml]
    run: [ingest, pushlog-real2/chair_tags.mcap, --pipeline, pipelines/real-ros2-tags.yaml, --out, "{out}"]
    out: pushlog-real2/trials
  - name: build-library
    deps: [pushlog-real2/trials]
    run: [build-library, pushlog-real2/trials, --out, "{out}"]
    out: pushlog-real2/libs/chair
  - name: plan
    deps: [pushlog-real2/libs/chair, datasets/maps/cluttered_room.yaml]
    run: [plan, --library, pushlog-real2/libs/chair, --map, datasets/maps/cluttered_room.yaml, --start, "4.5", "5.2", "0", --goal, "8.5", "4.8", "0", --tries, "8", --out, "{out}"]
    out: pushlog-real2/plan.mcap
  - name: execute
    deps: [pushlog-real2/plan.mcap]
    run: [execute, pushlog-real2/plan.mcap, --sensing, tags, --out, "{out}"]
    out: pushlog-real2/run.mcap
    ok_codes: [0, 8]
