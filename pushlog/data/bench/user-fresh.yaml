# The tour's libraries (11 configurations × 8 trials, one session, no mirrored twins
# recorded) on rooms and library draws no earlier change was judged on: five library seeds
# (4–8) per object, generated scenes of seeds 31 and 32, one task per scene; each first plan
# also predicted over 10 model executions.
#   pushlog bench --suite datasets/bench/user-fresh.yaml --planner pushlog --out bench-fresh/
objects:
  chair: {configs: 11, trials: 8}
  cart: {configs: 11, trials: 8}
  trolley: {configs: 11, trials: 8}
library_seeds: [4, 5, 6, 7, 8]
scenes:
  - {generate: office, seed: 31}
  - {generate: office, seed: 32}
  - {generate: ward, seed: 31}
  - {generate: doorways, seed: 31}
  - {generate: doorways, seed: 32}
  - {generate: corridor, seed: 31}
tasks_per_scene: 1
distance: [4.0, 7.0]
clearance: 0.2
seed: 300
max_pushes: 60
max_replans: 20
predict: 10
plan: {improve: 3000, risk_weight: 1.0, mirror_twins: true}
