name: trolley
description: 'serving trolley: two shelves on posts, four casters'
mass_kg: 9.4
footprint:
- - 0.42
  - 0.27
- - -0.42
  - 0.27
- - -0.42
  - -0.27
- - 0.42
  - -0.27
keyframe_every: 10
casters:
- swivel_xy:
  - 0.35
  - 0.2
  swivel_height: 0.09
  trail: 0.03
  wheel_radius: 0.03
- swivel_xy:
  - 0.35
  - -0.2
  swivel_height: 0.09
  trail: 0.03
  wheel_radius: 0.03
- swivel_xy:
  - -0.35
  - 0.2
  swivel_height: 0.09
  trail: 0.03
  wheel_radius: 0.03
- swivel_xy:
  - -0.35
  - -0.2
  swivel_height: 0.09
  trail: 0.03
  wheel_radius: 0.03
