%YAML:1.0
# A camera of a stereo rig, as EuRoC writes it (made-up values).
sensor_type: camera
comment: left camera

T_BS:
  cols: 4
  rows: 4
  data: [0.0, -1.0, 0.0, -0.02,
         1.0, 0.0, 0.0, -0.06,
         0.0, 0.0, 1.0, 0.01,
         0.0, 0.0, 0.0, 1.0]

rate_hz: 20
resolution: [640, 480]
camera_model: pinhole
intrinsics: [450.0, 450.0, 320.0, 240.0] #fu, fv, cu, cv
distortion_model: radial-tangential
distortion_coefficients: [-0.28, 0.07, 0.0002, 0.00002]
