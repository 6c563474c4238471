#include "gridwalk/map/stereo_depth.hpp"

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <limits>

#include "gridwalk/core/error.hpp"
#include "gridwalk/stereo/range_image.hpp"
#include "gridwalk/stereo/synthetic.hpp"

namespace gridwalk::map {
namespace {

stereo::MatcherOptions with_range(const stereo::StereoCalibration& c, const StereoDepthOptions& o) {
  FieldErrors e;
  if (o.edge_free_radius_px < 1 || o.edge_free_radius_px > 100)
    e.add("edge-free-radius", std::to_string(o.edge_free_radius_px), "1 to 100 px");
  if (!(o.edge_free_margin_m >= 0) || !std::isfinite(o.edge_free_margin_m))
    e.add("edge-free-margin", format_number(o.edge_free_margin_m), ">= 0 m");
  if (o.occlusion_slack_px < 0 || o.occlusion_slack_px > 100)
    e.add("occlusion-slack", std::to_string(o.occlusion_slack_px), "0 to 100 px");
  e.throw_if_any("bad stereo depth options");
  const stereo::DisparityRange r = stereo::disparity_range_for_depths(
      stereo::Rectifier(c).geometry(), o.depth_near_m, o.depth_far_m);
  stereo::MatcherOptions m = o.matcher;
  m.min_disparity = r.min_disparity;
  m.num_disparities = r.num_disparities;
  return m;
}

}  // namespace

stereo::MatcherOptions StereoDepthOptions::paper_matcher() {
  stereo::MatcherOptions m;
  m.window = 15;
  return m;
}

StereoDepth::StereoDepth(const stereo::StereoCalibration& calibration,
                         const StereoDepthOptions& options)
    : rectifier_(calibration),
      matcher_(with_range(calibration, options)),
      options_(options),
      camera_(rectifier_.geometry().left) {}

void StereoDepth::fill_half_occlusions(const stereo::DisparityImage& d, DepthFrame* out) const {
  const StereoCamera& g = rectifier_.geometry();
  const float margin = static_cast<float>(options_.edge_free_margin_m);
  const std::uint8_t kBorder = static_cast<std::uint8_t>(stereo::Rejection::kBorder);
  for (int y = 0; y < out->depth_m.rows; ++y) {
    float* z = out->depth_m[y];
    const std::uint8_t* reason = d.rejection[y];
    const std::uint8_t* near = d.nearer_than_range[y];
    int x = std::max(1, d.full_range_x);
    while (x < out->depth_m.cols) {
      if (std::isfinite(z[x])) {
        ++x;
        continue;
      }
      // A run [a, b) without a range, between ranged pixels (the matcher computed it all).
      const int a = x;
      bool usable = true;
      while (x < out->depth_m.cols && !std::isfinite(z[x])) {
        usable = usable && reason[x] != kBorder && !near[x];
        ++x;
      }
      const int b = x;
      if (!usable || b >= out->depth_m.cols || !std::isfinite(z[a - 1]) || z[a - 1] <= 0 ||
          z[b] <= 0)
        continue;
      const double far_d = g.disparity_of(z[a - 1]), near_d = g.disparity_of(z[b]);
      if (!(near_d - far_d >= 2) || b - a > near_d - far_d + options_.occlusion_slack_px)
        continue;
      const float free_to = z[a - 1] - margin;
      if (!(free_to > 0)) continue;
      // Only as many pixels as the disparities differ, from the farther side: those are the
      // background whatever else the run holds (pixels of the nearer surface by its edge that
      // the filters removed must not have their lines of sight cleared through it).
      const int n = std::min(b - a, static_cast<int>(std::floor(near_d - far_d)) - 1);
      for (int k = a; k < a + n; ++k) z[k] = -free_to;
    }
  }
}

Status StereoDepth::compute(const cv::Mat& left, const cv::Mat& right,
                            const Eigen::Isometry3d& X_WL, DepthFrame* out,
                            stereo::DisparityImage* disparity) {
  cv::Mat l, r;
  if (!rectifier_.rectify(left, right, &l, &r)) {
    return Status::error("images are " + std::to_string(left.cols) + "x" +
                         std::to_string(left.rows) + " and " + std::to_string(right.cols) + "x" +
                         std::to_string(right.rows) + "; the calibration is for " +
                         std::to_string(camera_.width_px) + "x" +
                         std::to_string(camera_.height_px));
  }
  stereo::DisparityImage& d = disparity ? *disparity : disparity_;
  if (Status s = matcher_.compute(l, r, &d); !s) return s;
  out->depth_m = stereo::disparity_to_depth(d.disparity_px, rectifier_.geometry(),
                                            options_.depth_near_m, options_.depth_far_m);
  if (options_.beyond_range_as_far) {
    const float far_depth = static_cast<float>(options_.depth_far_m);
    for (int y = 0; y < out->depth_m.rows; ++y) {
      float* z = out->depth_m[y];
      const std::uint8_t* far = d.beyond_range[y];
      for (int x = 0; x < out->depth_m.cols; ++x)
        if (far[x]) z[x] = far_depth;
    }
  }
  if (options_.occlusion_free_space) fill_half_occlusions(d, out);
  if (options_.edge_free_space) {
    // The nearest range around every pixel (invalid ones are +inf and never the minimum); a
    // pixel whose surface is nearer than the searched range counts as at its near end (an
    // upper bound), so that no line of sight beside a surface too near to be ranged is cleared
    // past it.
    const int k = 2 * options_.edge_free_radius_px + 1;
    cv::Mat1f bounded = out->depth_m.clone();
    const float near_depth = static_cast<float>(options_.depth_near_m);
    for (int y = 0; y < bounded.rows; ++y) {
      float* b = bounded[y];
      const std::uint8_t* near = d.nearer_than_range[y];
      for (int x = 0; x < bounded.cols; ++x)
        if (near[x]) b[x] = near_depth;
    }
    cv::Mat1f nearest;
    cv::erode(bounded, nearest, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(k, k)));
    const float margin = static_cast<float>(options_.edge_free_margin_m);
    const std::uint8_t kBorder = static_cast<std::uint8_t>(stereo::Rejection::kBorder);
    // Not where the disparity range was cut short, nor where such columns are in the radius:
    // a near surface at the image's left edge has no ranged pixels of its own to be nearest.
    const int x_from = d.full_range_x + options_.edge_free_radius_px;
    for (int y = 0; y < nearest.rows; ++y) {
      float* z = out->depth_m[y];
      const float* n = nearest[y];
      const std::uint8_t* reason = d.rejection[y];
      const std::uint8_t* near = d.nearer_than_range[y];
      for (int x = x_from; x < nearest.cols; ++x) {
        if (!std::isfinite(z[x]) && reason[x] != kBorder && !near[x] && std::isfinite(n[x]) &&
            n[x] > margin)
          z[x] = -(n[x] - margin);
      }
    }
  }
  out->camera = camera_;
  // p_rect = R p_raw, so the rectified camera is X_WL R^T.
  const cv::Matx33d& R = rectifier_.rotation();
  Eigen::Matrix3d R_rect_raw;
  for (int i = 0; i < 9; ++i) R_rect_raw(i / 3, i % 3) = R.val[i];
  out->X_WC = X_WL;
  out->X_WC.linear() = X_WL.linear() * R_rect_raw.transpose();
  return Status::ok();
}

}  // namespace gridwalk::map
