# The shipped benchmark suite of `pushlog bench`: scenes × objects × seeded tasks.
objects:
  chair: {configs: 11, trials: 8, sessions: 2, seed: 0}   # 2 sessions × 4 trials, merged
scenes:
  - datasets/maps/cluttered_room.yaml
  - datasets/maps/empty_15x15.yaml
tasks_per_scene: 4          # random collision-free start/goal pairs per scene and object
distance: [3.0, 5.0]        # metres between start and goal
seed: 0
max_pushes: 60
max_replans: 20
plan: {improve: 3000, risk_weight: 1.0}   # the anytime mode, as pushlog execute plans
