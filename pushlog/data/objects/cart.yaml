name: cart
description: 'food-tray cart: tall, four casters, narrow base'
mass_kg: 15.4
footprint:
- - 0.27
  - 0.22
- - -0.27
  - 0.22
- - -0.27
  - -0.22
- - 0.27
  - -0.22
keyframe_every: 8
tags:
- id: 10
  xyz:
  - 0.25
  - 0.0
  - 0.6
  rpy:
  - 1.570796
  - 0.0
  - 1.570796
  size: 0.1
- id: 11
  xyz:
  - 0.0
  - 0.2
  - 0.6
  rpy:
  - 1.570796
  - 0.0
  - 3.141593
  size: 0.1
- id: 12
  xyz:
  - -0.25
  - 0.0
  - 0.6
  rpy:
  - 1.570796
  - 0.0
  - -1.570796
  size: 0.1
- id: 13
  xyz:
  - 0.0
  - -0.2
  - 0.6
  rpy:
  - 1.570796
  - 0.0
  - 0.0
  size: 0.1
casters:
- swivel_xy:
  - 0.2
  - 0.15
  swivel_height: 0.08
  trail: 0.03
  wheel_radius: 0.03
- swivel_xy:
  - 0.2
  - -0.15
  swivel_height: 0.08
  trail: 0.03
  wheel_radius: 0.03
- swivel_xy:
  - -0.2
  - 0.15
  swivel_height: 0.08
  trail: 0.03
  wheel_radius: 0.03
- swivel_xy:
  - -0.2
  - -0.15
  swivel_height: 0.08
  trail: 0.03
  wheel_radius: 0.03
