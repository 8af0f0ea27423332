# A second judge nobody tuned on: user-fresh.yaml's recipe (the tour's libraries, 11
# configurations × 8 trials, one session, no mirrored twins recorded) with library seeds
# 9–13 and generated scenes of seeds 41 and 42. Added when the loop's aim was built after
# reading user-fresh.yaml's failures: a change is judged here, on draws it was not made on.
#   pushlog bench --suite datasets/bench/user-fresh2.yaml --planner pushlog --out bench-fresh2/
objects:
  chair: {configs: 11, trials: 8}
  cart: {configs: 11, trials: 8}
  trolley: {configs: 11, trials: 8}
library_seeds: [9, 10, 11, 12, 13]
scenes:
  - {generate: office, seed: 41}
  - {generate: office, seed: 42}
  - {generate: ward, seed: 41}
  - {generate: doorways, seed: 41}
  - {generate: doorways, seed: 42}
  - {generate: corridor, seed: 41}
tasks_per_scene: 1
distance: [4.0, 7.0]
clearance: 0.2
seed: 400
max_pushes: 60
max_replans: 20
predict: 10
plan: {improve: 3000, risk_weight: 1.0, mirror_twins: true}
