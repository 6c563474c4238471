floor: true
texture_seed: 1
boxes:
  - {min: [13, -3, 0], max: [13.2, 3, 3]}
gates:
  - {x: 4, thickness: 0.05, board_width: 2, board_height: 2, board_center_y: 0, opening_width: 1, opening_height: 1.2, opening_center_y: 0, opening_bottom: 0}
  - {x: 7, thickness: 0.05, board_width: 2, board_height: 2, board_center_y: 0, opening_width: 0.8, opening_height: 1.6, opening_center_y: 0, opening_bottom: 0}
  - {x: 10, thickness: 0.05, board_width: 2, board_height: 2, board_center_y: 0, opening_width: 0.8, opening_height: 1.6, opening_center_y: 0, opening_bottom: 0}
