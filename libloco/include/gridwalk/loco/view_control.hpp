#pragma once
/// @file
/// View direction control (paper IV-B, eq. 8 - 10): how far down to look so that the field of
/// view covers the robot's standard height H at the distance D.

namespace gridwalk::loco {

struct ViewDirection {
  double theta_l = 0;   //!< angle between the horizontal and the lower edge of the view [rad]
  double distance = 0;  //!< D: where the view covers heights 0 to H [m]
  double neck_pitch =
      0;  //!< q_n = theta_l - theta / 2: the optical axis below the horizontal [rad]
};

/// @param standard_height_m H, the robot's height in its standard walking posture
/// @param camera_height_m H_c, the camera's current height (0 < H_c < H)
/// @param vfov_rad theta, the vertical field of view
/// @throws InputError when the inputs are outside those ranges.
ViewDirection view_direction(double standard_height_m, double camera_height_m, double vfov_rad);

}  // namespace gridwalk::loco
