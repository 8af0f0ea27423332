# A lab's ROS 1 robot: AMCL localization (map -> odom -> base_link on /tf, /amcl_pose) and
# ar_track_alvar on the robot's camera (/ar_pose_marker, ar_track_alvar_msgs/AlvarMarkers).
#
#   .venv/bin/pushlog run pipelines/real-ros1-tags.yaml
#
# Here the recorder stands in for the robot (`record --sensing tags --format ros1` logs what
# such a robot logs, plus the ground truth on /ground_truth/*); point the ingest stage at
# your own bags instead (a directory or a quoted glob). The same file is the topic map
# (`topics:` below): pushlog ingest 'lab_bags/*.bag' --pipeline pipelines/real-ros1-tags.yaml
topics:
  frame: map
  robot: {tf: [map, base_link]}           # composed through odom, as tf does
  object:
    name: chair
    tags:
      frame_prefix: "ar_marker_"           # AlvarMarkers are read as camera -> ar_marker_<id>
      layout: ../objects/chair.yaml   # tags: [{id, xyz, rpy}] of the tag frames on the chair
  tracker: {max_gap_s: 1.0, gate_p: 0.001}
  command: {topic: /cmd_vel}
  events: {topic: /pushlog/events}         # optional: without it pushes are segmented from the data
stages:
  - name: record
    run: [record, --object, chair, --configs, "7", --trials, "8", --sensing, tags, --format, ros1, --out, "{out}"]
    out: pushlog-real/chair_tags.bag
  - name: ingest
    deps: [pushlog-real/chair_tags.bag, pipelines/real-ros1-tags.yaml]
    run: [ingest, pushlog-real/chair_tags.bag, --pipeline, pipelines/real-ros1-tags.yaml, --out, "{out}"]
    out: pushlog-real/trials
  - name: build-library
    deps: [pushlog-real/trials]
    run: [build-library, pushlog-real/trials, --out, "{out}"]
    out: pushlog-real/libs/chair
  - name: plan
    deps: [pushlog-real/libs/chair, datasets/maps/cluttered_room.yaml]
    run: [plan, --library, pushlog-real/libs/chair, --map, datasets/maps/cluttered_room.yaml, --start, "4.5", "5.2", "0", --goal, "8.5", "4.8", "0", --tries, "8", --out, "{out}"]
    out: pushlog-real/plan.mcap
  - name: execute
    deps: [pushlog-real/plan.mcap]
    run: [execute, pushlog-real/plan.mcap, --sensing, tags, --out, "{out}"]
    out: pushlog-real/run.mcap
    ok_codes: [0, 8]
