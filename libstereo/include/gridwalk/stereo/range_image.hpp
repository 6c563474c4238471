#pragma once
/// @file
/// Disparity -> range image in the camera frame.

#include <opencv2/core.hpp>

#include "gridwalk/stereo/calibration.hpp"

namespace gridwalk::stereo {

/// Points of the rectified left camera frame C (x right, y down, z forward) [m], one per pixel;
/// NaN in all three coordinates where the disparity is invalid or the depth is outside the range.
struct RangeImage {
  cv::Mat3f p_C;
  /// Number of pixels with a point.
  int valid_count() const;
};

/// Converts a left-view disparity [px] to points: Z = f B / (d + doffs), X = (u - cx) Z / f,
/// Y = (v - cy) Z / f (through cv::reprojectImageTo3D). Depths outside [z_min_m, z_max_m] are NaN.
RangeImage disparity_to_range(const cv::Mat1f& disparity_px, const StereoGeometry& geometry,
                              double z_min_m = 0.0, double z_max_m = 1e9);

/// The depth Z alone of disparity_to_range() (the same values, as float), +infinity where there
/// is no point: a fraction of its cost where the map needs only depths.
cv::Mat1f disparity_to_depth(const cv::Mat1f& disparity_px, const StereoGeometry& geometry,
                             double z_min_m = 0.0, double z_max_m = 1e9);

}  // namespace gridwalk::stereo
