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
  stereo::Rectifier rectifier_;
  stereo::SadMatcher matcher_;
  StereoDepthOptions options_;
  PinholeCamera camera_;
  stereo::DisparityImage disparity_;
};

/// The camera of a rectified geometry.
PinholeCamera pinhole_of(const stereo::StereoGeometry& g);

}  // namespace gridwalk::map
