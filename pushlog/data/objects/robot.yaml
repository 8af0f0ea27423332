name: robot
description: CoBot-like omnidirectional base with a basket in front
mass_kg: 40.0
radius: 0.25
footprint:
- - -0.231
  - -0.0957
- - -0.1768
  - -0.1768
- - -0.0957
  - -0.231
- - -0.0
  - -0.25
- - 0.0957
  - -0.231
- - 0.39
  - -0.21
- - 0.39
  - 0.21
- - 0.0957
  - 0.231
- - 0.0
  - 0.25
- - -0.0957
  - 0.231
- - -0.1768
  - 0.1768
- - -0.231
  - 0.0957
- - -0.25
  - 0.0
max_force_n: 400.0
max_torque_nm: 80.0
camera:
  xyz:
  - 0.05
  - 0.0
  - 0.9
  pitch_deg: 30.0
  fov_deg:
  - 87.0
  - 58.0
  range_m:
  - 0.3
  - 3.5
