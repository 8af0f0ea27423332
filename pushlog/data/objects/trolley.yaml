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
tags:
- id: 20
  xyz:
  - 0.4
  - 0.0
  - 0.7
  rpy:
  - 1.570796
  - 0.0
  - 1.570796
  size: 0.1
- id: 21
  xyz:
  - 0.0
  - 0.25
  - 0.7
  rpy:
  - 1.570796
  - 0.0
  - 3.141593
  size: 0.1
- id: 22
  xyz:
  - -0.4
  - 0.0
  - 0.7
  rpy:
  - 1.570796
  - 0.0
  - -1.570796
  size: 0.1
- id: 23
  xyz:
  - 0.0
  - -0.25
  - 0.7
  rpy:
  - 1.570796
  - 0.0
  - 0.0
  size: 0.1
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
