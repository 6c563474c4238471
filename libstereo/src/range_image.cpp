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
  cv::Matx44d Q(1, 0, 0, -g.cx_px,    //
                0, 1, 0, -g.cy_px,    //
                0, 0, 0, g.focal_px,  //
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

}  // namespace gridwalk::stereo
