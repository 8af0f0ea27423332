# Generalization suite of `pushlog bench`: generated scenes nobody tuned the planner on.
# 6 scenes of four families (pushlog/planning/scenes.py) × the three objects × 8 tasks,
# pushlog and the baseline on the same tasks: 144 tasks, 288 executions.
#   pushlog bench --suite datasets/bench/generalization.yaml --out bench-gen/
#   pushlog bench --suite datasets/bench/generalization.yaml --tasks-per-scene 2 --out quick/
# Libraries: 23 configurations × 8 trials (2 sessions of 4), pushes of 0.5–3 s: the short
# ones are nudges, what gets an object out from next to an obstacle; the configurations in
# mirrored pairs (record --mirror), so that an object along a wall on either side has a
# push that moves it off.
objects:
  chair: {configs: 23, trials: 8, sessions: 2, seed: 0, duration_range: [0.5, 3.0], mirror: true}
  cart: {configs: 23, trials: 8, sessions: 2, seed: 0, duration_range: [0.5, 3.0], mirror: true}
  trolley: {configs: 23, trials: 8, sessions: 2, seed: 0, duration_range: [0.5, 3.0], mirror: true}
scenes:
  - {generate: office, seed: 0}
  - {generate: office, seed: 1}
  - {generate: ward, seed: 0}
  - {generate: doorways, seed: 0}
  - {generate: doorways, seed: 1}
  - {generate: corridor, seed: 0}
tasks_per_scene: 8          # per scene and object
distance: [4.0, 7.0]        # metres between start and goal
clearance: 0.2              # start and goal at least this far from every obstacle
seed: 100
max_pushes: 60
max_replans: 20
plan: {improve: 3000, risk_weight: 1.0}   # the anytime mode, as pushlog execute plans
