# Denser rooms nobody tuned on: the office and doorways families (where user-fresh.yaml's
# runs failed) at 1.5× their furniture with 3 parked objects, scene seeds 51–53; the tour's
# libraries (11 × 8, no mirrored twins recorded) with library seeds 14–18; one task a room.
#   pushlog bench --suite datasets/bench/user-dense.yaml --planner pushlog --out bench-dense/
objects:
  chair: {configs: 11, trials: 8}
  cart: {configs: 11, trials: 8}
  trolley: {configs: 11, trials: 8}
library_seeds: [14, 15, 16, 17, 18]
scenes:
  - {generate: office, seed: 51, density: 1.5, parked: 3}
  - {generate: office, seed: 52, density: 1.5, parked: 3}
  - {generate: office, seed: 53, density: 1.5, parked: 3}
  - {generate: doorways, seed: 51, density: 1.5, parked: 3}
  - {generate: doorways, seed: 52, density: 1.5, parked: 3}
  - {generate: doorways, seed: 53, density: 1.5, parked: 3}
tasks_per_scene: 1
distance: [4.0, 7.0]
clearance: 0.2
seed: 500
max_pushes: 60
max_replans: 20
plan: {improve: 3000, risk_weight: 1.0, mirror_twins: true}
