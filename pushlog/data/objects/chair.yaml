name: chair
description: 'office chair: five casters on a star base, seat and backrest'
mass_kg: 13.25
footprint:
- - 0.36
  - 0.0
- - 0.1112
  - 0.3424
- - -0.2912
  - 0.2116
- - -0.2912
  - -0.2116
- - 0.1112
  - -0.3424
keyframe_every: 10
tags:
- id: 0
  xyz:
  - 0.23
  - 0.0
  - 0.45
  rpy:
  - 1.570796
  - 0.0
  - 1.570796
  size: 0.1
- id: 1
  xyz:
  - 0.0
  - 0.23
  - 0.45
  rpy:
  - 1.570796
  - 0.0
  - 3.141593
  size: 0.1
- id: 2
  xyz:
  - 0.0
  - -0.23
  - 0.45
  rpy:
  - 1.570796
  - 0.0
  - 0.0
  size: 0.1
- id: 3
  xyz:
  - -0.24
  - 0.0
  - 0.72
  rpy:
  - 1.570796
  - 0.0
  - -1.570796
  size: 0.1
casters:
- swivel_xy:
  - 0.3
  - 0.0
  swivel_height: 0.08
  trail: 0.035
  wheel_radius: 0.025
- swivel_xy:
  - 0.0927
  - 0.2853
  swivel_height: 0.08
  trail: 0.035
  wheel_radius: 0.025
- swivel_xy:
  - -0.2427
  - 0.1763
  swivel_height: 0.08
  trail: 0.035
  wheel_radius: 0.025
- swivel_xy:
  - -0.2427
  - -0.1763
  swivel_height: 0.08
  trail: 0.035
  wheel_radius: 0.025
- swivel_xy:
  - 0.0927
  - -0.2853
  swivel_height: 0.08
  trail: 0.035
  wheel_radius: 0.025
