# gridwalk step file (format: README, "Step files"). The robot starts standing with its soles at
# `start`; each step moves one foot to `to` (x, y [m], yaw [rad] of the sole in the world) while the
# mass point's height z_c (the paper's waist height) moves to `waist_height`.
# The paper's Fig. 9 / 10 case: walk 3 m; 3 s after the start, stretch the right arm forward and
# the left arm leftward over 5 s.
stand_before: 1.6
stand_after: 3.0
defaults: {single_support: 0.7, double_support: 0.1}
start: {left: [0.0, 0.095, 0.0], right: [0.0, -0.095, 0.0], waist_height: 0.73}
steps:
  - {foot: right, to: [0.250, -0.095, 0.0]}
  - {foot: left, to: [0.500, 0.095, 0.0]}
  - {foot: right, to: [0.750, -0.095, 0.0]}
  - {foot: left, to: [1.000, 0.095, 0.0]}
  - {foot: right, to: [1.250, -0.095, 0.0]}
  - {foot: left, to: [1.500, 0.095, 0.0]}
  - {foot: right, to: [1.750, -0.095, 0.0]}
  - {foot: left, to: [2.000, 0.095, 0.0]}
  - {foot: right, to: [2.250, -0.095, 0.0]}
  - {foot: left, to: [2.500, 0.095, 0.0]}
  - {foot: right, to: [2.750, -0.095, 0.0]}
  - {foot: left, to: [3.000, 0.095, 0.0]}
  - {foot: right, to: [3.000, -0.095, 0.0]}
motions:
  - {start: 3.0, duration: 5.0, joints: {RARM_SHOULDER_P: -1.5708, LARM_SHOULDER_R: 1.5708}}
