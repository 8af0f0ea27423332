# Libraries as a user first records them, with the fewest trials: 11 configurations × 3 trials,
# one session, no mirrored twins, the recorder's default push durations; three draws each.
#   pushlog bench --suite datasets/bench/user-3-trials.yaml --planner pushlog --out bench-user3/
# The same as user.yaml with 3 trials a push: covariances from three outcomes.
objects:
  chair: {configs: 11, trials: 3}
  cart: {configs: 11, trials: 3}
  trolley: {configs: 11, trials: 3}
library_seeds: [1, 2, 3]
scenes:
  - {generate: office, seed: 11}
  - {generate: office, seed: 12}
  - {generate: ward, seed: 11}
  - {generate: doorways, seed: 11}
  - {generate: doorways, seed: 12}
  - {generate: corridor, seed: 11}
tasks_per_scene: 2
distance: [4.0, 7.0]
clearance: 0.2
seed: 100
max_pushes: 60
max_replans: 20
plan: {improve: 3000, risk_weight: 1.0}   # as pushlog execute plans
