#pragma once
/// @file
/// The one camera model of libstereo, libmap and sim: a pinhole camera, and a rectified stereo
/// pair seen from its left camera. Camera frame: x right, y down, z forward; pixel (u, v) has its
/// centre at integer coordinates.

#include <string>

namespace gridwalk {

/// u = fx_px x / z + cx_px, v = fy_px y / z + cy_px.
struct PinholeCamera {
  double fx_px = 0, fy_px = 0;  //!< focal lengths [px]
  double cx_px = 0, cy_px = 0;  //!< principal point, column and row [px]
  int width_px = 0, height_px = 0;

  /// Square pixels, the principal point in the middle of the image ((width - 1) / 2,
  /// (height - 1) / 2), and this vertical field of view [deg].
  static PinholeCamera from_vfov(int width_px, int height_px, double vfov_deg);
  double vfov_deg() const;  //!< the vertical field of view [deg]
  double hfov_deg() const;  //!< the horizontal one [deg]
};

/// A rectified stereo pair, from its left camera: a point at depth Z [m] has disparity
/// d = left.fx_px * baseline_m / Z - doffs_px [px].
struct StereoCamera {
  PinholeCamera left;
  double baseline_m = 0;  //!< between the optical centres [m]
  double doffs_px = 0;    //!< cx_right - cx_left [px] (Middlebury's "doffs")

  /// Depth [m] of a disparity [px]; infinity when d + doffs <= 0.
  double depth_of(double disparity_px) const;
  /// Disparity [px] of a depth [m].
  double disparity_of(double depth_m) const;
};

}  // namespace gridwalk
