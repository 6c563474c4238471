# gridwalk step file (format: README, "Step files"). The robot starts standing with its soles at
# `start`; each step moves one foot to `to` (x, y [m], yaw [rad] of the sole in the world) while the
# mass point's height z_c (the paper's waist height) moves to `waist_height`.
# JVRC-1 (with --robot-config datasets/robots/jvrc1.yaml) ducking as low as the step planner lets
# it: from its standard 0.834 m down to 0.807 m with the trunk bent 0.2 rad forward over one step
# (the planner's lowest posture: its knees' 100 N m effort limit bounds the mass point, the
# configuration the trunk), two steps low, then up.
stand_before: 1.6
stand_after: 2.0
defaults: {single_support: 0.7, double_support: 0.1}
start: {left: [0.0, 0.096, 0.0], right: [0.0, -0.096, 0.0], waist_height: 0.834}
steps:
  - {foot: right, to: [0.200, -0.096, 0.0]}
  - {foot: left, to: [0.400, 0.096, 0.0], waist_height: 0.807, upper_body: {WAIST_P: 0.2}}
  - {foot: right, to: [0.550, -0.096, 0.0]}
  - {foot: left, to: [0.700, 0.096, 0.0]}
  - {foot: right, to: [0.900, -0.096, 0.0], waist_height: 0.834, upper_body: {WAIST_P: 0.0}}
  - {foot: left, to: [1.100, 0.096, 0.0]}
  - {foot: right, to: [1.300, -0.096, 0.0]}
  - {foot: left, to: [1.300, 0.096, 0.0]}
