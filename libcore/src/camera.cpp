#include "gridwalk/core/camera.hpp"

#include <cmath>
#include <limits>

namespace gridwalk {

PinholeCamera PinholeCamera::from_vfov(int width_px, int height_px, double vfov_deg) {
  PinholeCamera c;
  c.fx_px = c.fy_px = 0.5 * height_px / std::tan(0.5 * vfov_deg * M_PI / 180.0);
  c.cx_px = 0.5 * (width_px - 1);
  c.cy_px = 0.5 * (height_px - 1);
  c.width_px = width_px;
  c.height_px = height_px;
  return c;
}

double PinholeCamera::vfov_deg() const {
  return 2 * std::atan(0.5 * height_px / fy_px) * 180.0 / M_PI;
}

double PinholeCamera::hfov_deg() const {
  return 2 * std::atan(0.5 * width_px / fx_px) * 180.0 / M_PI;
}

double StereoCamera::depth_of(double disparity_px) const {
  const double d = disparity_px + doffs_px;
  return d > 0 ? left.fx_px * baseline_m / d : std::numeric_limits<double>::infinity();
}

double StereoCamera::disparity_of(double depth_m) const {
  return left.fx_px * baseline_m / depth_m - doffs_px;
}

}  // namespace gridwalk
