# gridwalk step file (format: README, "Step files"). Ducking under 1.2 m: over the second step the
# mass point goes down to 0.50 m and the trunk pitches forward 0.75 rad, so that the robot's
# height is under 1.2 m for the next two steps; over the fifth step it comes back up.
stand_before: 1.6
stand_after: 2.0
defaults: {single_support: 0.8, double_support: 0.15}
start: {left: [0.0, 0.095, 0.0], right: [0.0, -0.095, 0.0], waist_height: 0.73}
steps:
  - {foot: right, to: [0.20, -0.095, 0.0]}
  - {foot: left, to: [0.40, 0.095, 0.0], waist_height: 0.50, upper_body: {CHEST_P: 0.75}}
  - {foot: right, to: [0.60, -0.095, 0.0]}
  - {foot: left, to: [0.80, 0.095, 0.0]}
  - {foot: right, to: [1.00, -0.095, 0.0], waist_height: 0.73, upper_body: {CHEST_P: 0.0}}
  - {foot: left, to: [1.20, 0.095, 0.0]}
  - {foot: right, to: [1.40, -0.095, 0.0]}
  - {foot: left, to: [1.40, 0.095, 0.0]}
