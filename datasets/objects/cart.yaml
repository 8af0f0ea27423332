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
