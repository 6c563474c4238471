#pragma once
/// @file
/// From a stereo pair to the depth frame the map takes: rectify, SAD stereo, disparity to depth,
/// and the pose of the rectified left camera.

#include <optional>

#include "gridwalk/core/status.hpp"
#include "gridwalk/map/dense_map.hpp"
#include "gridwalk/stereo/calibration.hpp"
#include "gridwalk/stereo/matcher.hpp"

namespace gridwalk::map {

struct StereoDepthOptions {
  stereo::MatcherOptions matcher = paper_matcher();  //!< its disparity range is set from the depths
  double depth_near_m = 1.0;                         //!< searched depths (paper: 1 m to 10 m)
  double depth_far_m = 10.0;
  /// (Extension) pixels whose best match is at the smallest disparity searched (the surface is
  /// farther than depth_far) get the depth depth_far, so that the map sees the space in front
  /// of them as vacant; off, they have no range (the paper) and that space stays Unknown.
  bool beyond_range_as_far = false;
  /// (Extension) pixels without a range that have ranged pixels within edge_free_radius_px
  /// (along depth edges, where the SAD window straddles two surfaces) get a free-only line of
  /// sight up to the nearest of those ranges less edge_free_margin_m (a negative depth, see
  /// DepthFrame): whatever the pixel sees is at least that far. Off (the paper), such lines of
  /// sight stay Unknown. An obstacle smaller than the radius with no ranged pixel of its own
  /// would be missed. Pixels the matcher did not compute (the image's border) and the columns
  /// by the left edge where the disparity range was cut short, with the radius beside them,
  /// never get one: nothing is known of what they see (a board at the image's edge beside an
  /// opening onto the far floor was cleared). Nor does a pixel whose surface is nearer than the
  /// searched depths (the limit filter at the largest disparity), and such a pixel bounds its
  /// neighbours' lines of sight at depth_near_m (a board too near to be ranged beside an
  /// opening was cleared otherwise).
  bool edge_free_space = false;
  int edge_free_radius_px = 7;
  double edge_free_margin_m = 0.1;
  /// (Extension) the half-occluded background: along a row, a run of pixels without a range
  /// with a farther range on its left and a nearer one on its right, no wider than their
  /// disparities differ plus occlusion_slack_px, is the background just left of a nearer
  /// surface's left edge, which the right camera cannot see (up to the baseline wide at that
  /// surface's depth: beside an opening's right edge, its space looked like board). The run's
  /// first pixels from the farther side, as many as the disparities differ less one, get a
  /// free-only line of sight to the farther range less edge_free_margin_m (the rest of the run
  /// may be the nearer surface's edge, which the filters removed). Off (the paper), they stay
  /// Unknown.
  bool occlusion_free_space = false;
  int occlusion_slack_px = 9;
  /// The paper's settings for its 616 x 472 images: window 15, otherwise the matcher's defaults.
  static stereo::MatcherOptions paper_matcher();
};

class StereoDepth {
 public:
  /// @throws InputError on a bad calibration or options.
  StereoDepth(const stereo::StereoCalibration& calibration, const StereoDepthOptions& options);

  /// Depth of the rectified left camera. X_WL: the raw left camera in the world; the output pose
  /// is the rectified camera's. Per-frame errors (sizes) come back as a Status.
  Status compute(const cv::Mat& left, const cv::Mat& right, const Eigen::Isometry3d& X_WL,
                 DepthFrame* out, stereo::DisparityImage* disparity = nullptr);

  const PinholeCamera& camera() const { return camera_; }
  const stereo::MatcherOptions& matcher_options() const { return matcher_.options(); }

 private:
  // StereoDepthOptions::occlusion_free_space on `out`'s depths.
  void fill_half_occlusions(const stereo::DisparityImage& d, DepthFrame* out) const;
  stereo::Rectifier rectifier_;
  stereo::SadMatcher matcher_;
  StereoDepthOptions options_;
  PinholeCamera camera_;
  stereo::DisparityImage disparity_;
};

}  // namespace gridwalk::map
