# Learning suite of `pushlog bench --rounds`: do libraries get better from their own use?
# Generated scenes of the four families with seeds no other suite uses (2), the three
# objects recorded as in generalization.yaml (23 configurations × 8 trials, 2 sessions).
# Each round runs the 2 tasks per scene and object below ("same", every round) and 2
# fresh ones drawn for that round: 48 executions a round.
#   pushlog bench --suite datasets/bench/learning.yaml --rounds 3 --out learning/
objects:
  chair: {configs: 23, trials: 8, sessions: 2, seed: 0, duration_range: [0.5, 3.0]}
  cart: {configs: 23, trials: 8, sessions: 2, seed: 0, duration_range: [0.5, 3.0]}
  trolley: {configs: 23, trials: 8, sessions: 2, seed: 0, duration_range: [0.5, 3.0]}
scenes:
  - {generate: office, seed: 2}
  - {generate: ward, seed: 2}
  - {generate: doorways, seed: 2}
  - {generate: corridor, seed: 2}
tasks_per_scene: 2
distance: [4.0, 7.0]
clearance: 0.2
seed: 200
max_pushes: 60
max_replans: 20
