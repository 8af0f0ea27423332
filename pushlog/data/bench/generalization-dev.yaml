# The development split of the generalization suite: the scenes and tasks pushlog's
# execution was tuned on (scene seeds 10, task seed 7). Judge a change on
# generalization.yaml (scene seeds 0 and 1, task seed 100), never on this one.
#   pushlog bench --suite datasets/bench/generalization-dev.yaml --planner pushlog --out dev/
objects:
  chair: {configs: 23, trials: 8, sessions: 2, seed: 0, duration_range: [0.5, 3.0], mirror: true}
  cart: {configs: 23, trials: 8, sessions: 2, seed: 0, duration_range: [0.5, 3.0], mirror: true}
  trolley: {configs: 23, trials: 8, sessions: 2, seed: 0, duration_range: [0.5, 3.0], mirror: true}
scenes:
  - {generate: office, seed: 10}
  - {generate: ward, seed: 10}
  - {generate: doorways, seed: 10}
  - {generate: corridor, seed: 10}
tasks_per_scene: 3
distance: [4.0, 7.0]
clearance: 0.2
seed: 7
max_pushes: 60
max_replans: 20
plan: {improve: 3000, risk_weight: 1.0}   # as generalization.yaml
