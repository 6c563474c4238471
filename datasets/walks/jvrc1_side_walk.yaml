# gridwalk step file (format: docs/formats.md, "Step files"). JVRC-1 stepping sideways as the
# step planner has it on a course (with --robot-config datasets/robots/jvrc1.yaml): 0.25 m
# forward a step while the path moves right, the leading sole landing 0.05 m beyond the
# standard spacing (steps.max_step_out) and the trailing one closing to 0.02 m between the
# soles' inner edges: 0.56 m to the right in 8 steps, the mass point at 0.82 m.
stand_before: 1.6
stand_after: 2.0
defaults: {single_support: 0.7, double_support: 0.1}
start: {left: [0.0, 0.095, 0.0], right: [0.0, -0.095, 0.0], waist_height: 0.82}
steps:
  - {foot: right, to: [0.2500, -0.0950, 0.0]}
  - {foot: left, to: [0.5000, 0.0950, 0.0]}
  - {foot: right, to: [0.7500, -0.1450, 0.0]}
  - {foot: left, to: [1.0000, -0.0450, 0.0]}
  - {foot: right, to: [1.2500, -0.2850, 0.0]}
  - {foot: left, to: [1.5000, -0.1850, 0.0]}
  - {foot: right, to: [1.7500, -0.4250, 0.0]}
  - {foot: left, to: [2.0000, -0.3250, 0.0]}
  - {foot: right, to: [2.2500, -0.5650, 0.0]}
  - {foot: left, to: [2.5000, -0.4650, 0.0]}
  - {foot: right, to: [2.5000, -0.6550, 0.0]}
