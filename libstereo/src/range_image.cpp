#include "gridwalk/stereo/range_image.hpp"

#include <cmath>
#include <limits>
#include <opencv2/calib3d.hpp>

namespace gridwalk::stereo {

int RangeImage::valid_count() const {
  int n = 0;
  for (int y = 0; y < p_C.rows; ++y) {
    const cv::Vec3f* row = p_C[y];
    for (int x = 0; x < p_C.cols; ++x) n += std::isfinite(row[x][2]) ? 1 : 0;
  }
  return n;
}

RangeImage disparity_to_range(const cv::Mat1f& disparity_px, const StereoGeometry& g,
                              double z_min_m, double z_max_m) {
  // OpenCV's reprojection matrix for a rectified pair (stereoRectify's Q).
  cv::Matx44d Q(1, 0, 0, -g.left.cx_px,  //
                0, 1, 0, -g.left.cy_px,  //
                0, 0, 0, g.left.fx_px,   //
                0, 0, 1.0 / g.baseline_m, g.doffs_px / g.baseline_m);
  cv::Mat1f finite_disparity = disparity_px.clone();
  finite_disparity.setTo(0, ~(disparity_px == disparity_px) |
                                (disparity_px == std::numeric_limits<float>::infinity()) |
                                (disparity_px == -std::numeric_limits<float>::infinity()));
  RangeImage out;
  cv::reprojectImageTo3D(finite_disparity, out.p_C, Q, false, CV_32F);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int y = 0; y < disparity_px.rows; ++y) {
    const float* d = disparity_px[y];
    cv::Vec3f* p = out.p_C[y];
    for (int x = 0; x < disparity_px.cols; ++x) {
      const bool ok =
          std::isfinite(d[x]) && d[x] + g.doffs_px > 0 && p[x][2] >= z_min_m && p[x][2] <= z_max_m;
      if (!ok) p[x] = cv::Vec3f(nan, nan, nan);
    }
  }
  return out;
}

cv::Mat1f disparity_to_depth(const cv::Mat1f& disparity_px, const StereoGeometry& g, double z_min_m,
                             double z_max_m) {
  // As cv::reprojectImageTo3D computes Z with the Q above: Z = Q23 / (Q32 d + Q33).
  const double q23 = g.left.fx_px, q32 = 1.0 / g.baseline_m, q33 = g.doffs_px / g.baseline_m;
  const float inf = std::numeric_limits<float>::infinity();
  cv::Mat1f z(disparity_px.size());
  for (int y = 0; y < disparity_px.rows; ++y) {
    const float* d = disparity_px[y];
    float* out = z[y];
    for (int x = 0; x < disparity_px.cols; ++x) {
      out[x] = inf;
      if (!std::isfinite(d[x]) || !(d[x] + g.doffs_px > 0)) continue;
      const double iW = 1. / (q33 + q32 * static_cast<double>(d[x]));
      const float Z = static_cast<float>(q23 * iW);
      if (Z >= z_min_m && Z <= z_max_m) out[x] = Z;
    }
  }
  return z;
}

}  // namespace gridwalk::stereo
