gates:
  - {x: 5, thickness: 0.05, board_width: 3, board_height: 2, openings: [{width: 0.8, height: 1.5, center_y: -0.8}, {width: 0.6, height: 1.0, center_y: 0.7, bottom: 0.2}]}
boxes:
  - {min: [9, -3, 0], max: [9.2, 3, 3]}
