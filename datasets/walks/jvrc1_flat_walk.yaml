# gridwalk step file (format: README, "Step files"). The robot starts standing with its soles at
# `start`; each step moves one foot to `to` (x, y [m], yaw [rad] of the sole in the world) while the
# mass point's height z_c (the paper's waist height) moves to `waist_height`.
# JVRC-1's flat walk (with --robot-config datasets/robots/jvrc1.yaml): 8 steps of 0.25 m with the
# mass point at 0.82 m, 0.1 s double and 0.7 s single support. Lower, its knees pass the URDF's
# 100 N m effort limit (at 0.73 m, the project robot's height, it falls in the second step).
stand_before: 1.6
stand_after: 2.0
defaults: {single_support: 0.7, double_support: 0.1}
start: {left: [0.0, 0.095, 0.0], right: [0.0, -0.095, 0.0], waist_height: 0.82}
steps:
  - {foot: right, to: [0.250, -0.095, 0.0]}
  - {foot: left, to: [0.500, 0.095, 0.0]}
  - {foot: right, to: [0.750, -0.095, 0.0]}
  - {foot: left, to: [1.000, 0.095, 0.0]}
  - {foot: right, to: [1.250, -0.095, 0.0]}
  - {foot: left, to: [1.500, 0.095, 0.0]}
  - {foot: right, to: [1.750, -0.095, 0.0]}
  - {foot: left, to: [2.000, 0.095, 0.0]}
  - {foot: right, to: [2.000, -0.095, 0.0]}
