# gridwalk step file (format: README, "Step files"). A 3 m straight walk at the standard waist
# height (12 steps of 0.25 m, feet together at the end), then 3 s of standing.
stand_before: 1.6
stand_after: 3.0
defaults: {single_support: 0.7, double_support: 0.1}
start: {left: [0.0, 0.095, 0.0], right: [0.0, -0.095, 0.0], waist_height: 0.73}
steps:
  - {foot: right, to: [0.25, -0.095, 0.0]}
  - {foot: left, to: [0.50, 0.095, 0.0]}
  - {foot: right, to: [0.75, -0.095, 0.0]}
  - {foot: left, to: [1.00, 0.095, 0.0]}
  - {foot: right, to: [1.25, -0.095, 0.0]}
  - {foot: left, to: [1.50, 0.095, 0.0]}
  - {foot: right, to: [1.75, -0.095, 0.0]}
  - {foot: left, to: [2.00, 0.095, 0.0]}
  - {foot: right, to: [2.25, -0.095, 0.0]}
  - {foot: left, to: [2.50, 0.095, 0.0]}
  - {foot: right, to: [2.75, -0.095, 0.0]}
  - {foot: left, to: [3.00, 0.095, 0.0]}
  - {foot: right, to: [3.00, -0.095, 0.0]}
