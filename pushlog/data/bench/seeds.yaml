# Library-seed suite of `pushlog bench`: the generalization suite's recipe, judged over five
# draws of each object's library, in generated rooms of the same families with other seeds.
# A user's recording is one draw of the trials; a result that holds for one draw (the
# generalization suite records every object with seed 0) is not yet a result.
#   pushlog bench --suite datasets/bench/seeds.yaml --planner pushlog --out bench-seeds/
# 6 scenes × 3 objects × 2 tasks × 5 library seeds: 180 executions per planner. summary.md
# gets a "Per library seed" table: the placed share of each seed and its spread.
objects:
  chair: {configs: 23, trials: 8, sessions: 2, duration_range: [0.5, 3.0], mirror: true}
  cart: {configs: 23, trials: 8, sessions: 2, duration_range: [0.5, 3.0], mirror: true}
  trolley: {configs: 23, trials: 8, sessions: 2, duration_range: [0.5, 3.0], mirror: true}
library_seeds: [1, 2, 3, 4, 5]
scenes:
  - {generate: office, seed: 11}
  - {generate: office, seed: 12}
  - {generate: ward, seed: 11}
  - {generate: doorways, seed: 11}
  - {generate: doorways, seed: 12}
  - {generate: corridor, seed: 11}
tasks_per_scene: 2          # per scene, object and library seed
distance: [4.0, 7.0]
clearance: 0.2
seed: 100
max_pushes: 60
max_replans: 20
plan: {improve: 3000, risk_weight: 1.0}   # as generalization.yaml
