#pragma once
/// @file
/// Stereo calibration files and rectification (the paper's distortion / shield conversion table
/// is OpenCV's per-pixel remap maps).

#include <opencv2/core.hpp>

#include <string>
#include <vector>
#include "gridwalk/core/camera.hpp"

namespace gridwalk::stereo {

/// The geometry of a rectified stereo pair, seen from the rectified left camera (the project's
/// one camera model, gridwalk::StereoCamera): a point at depth Z [m] has disparity
/// d = left.fx_px * baseline_m / Z - doffs_px [px].
using StereoGeometry = gridwalk::StereoCamera;
/// Its images' size.
inline cv::Size image_size(const StereoGeometry& g) {
  return cv::Size(g.left.width_px, g.left.height_px);
}

/// A disparity search range: [min_disparity, min_disparity + num_disparities - 1] [px].
struct DisparityRange {
  int min_disparity = 0;
  int num_disparities = 0;
};
/// The disparities of depths [z_near_m, z_far_m] (paper: 1 m to 10 m), the count rounded up to a
/// multiple of 16. @throws InputError when the depths are not 0 < near < far.
DisparityRange disparity_range_for_depths(const StereoGeometry& geometry, double z_near_m,
                                          double z_far_m);

/// Calibration of a stereo rig, in OpenCV's convention: p_right = R * p_left + T [m].
struct StereoCalibration {
  cv::Size image_size;
  cv::Matx33d K_left = cv::Matx33d::eye();
  cv::Matx33d K_right = cv::Matx33d::eye();
  std::vector<double> D_left;   //!< OpenCV distortion coefficients (may be empty)
  std::vector<double> D_right;  //!< OpenCV distortion coefficients (may be empty)
  cv::Matx33d R = cv::Matx33d::eye();
  cv::Vec3d T{0, 0, 0};  //!< Left-to-right translation [m]; a horizontal rig has T = (-B, 0, 0)
  /// True when the images are already rectified (a Middlebury calib.txt): no remap is done and
  /// K_right may differ from K_left only in cx (doffs).
  bool rectified = false;

  /// Geometry of the rectified pair. For a rig that is not rectified this is the geometry after
  /// Rectifier has been applied.
  StereoGeometry rectified_geometry() const;
};

/// Reads a calibration file: a Middlebury `calib.txt` (cam0=[...], baseline= in mm, doffs=,
/// width=, height=) or an OpenCV FileStorage YAML/XML with `image_width`, `image_height`, `K1`,
/// `D1`, `K2`, `D2`, `R`, `T` (`M1`/`M2` accepted for `K1`/`K2`; T in metres).
/// @throws InputError naming the file and the key that is missing or bad.
StereoCalibration load_calibration(const std::string& path);

/// Writes `calibration` as OpenCV FileStorage YAML (atomically); load_calibration reads it back.
void save_calibration_yaml(const std::string& path, const StereoCalibration& calibration);

/// Distortion correction and rectification through precomputed per-pixel maps.
class Rectifier {
 public:
  /// @throws InputError when the calibration is degenerate (zero baseline, singular K).
  explicit Rectifier(const StereoCalibration& calibration);

  /// True when remapping is a no-op (already rectified, no distortion).
  bool is_identity() const { return identity_; }
  const StereoGeometry& geometry() const { return geometry_; }
  /// R_rect_raw: rotation from the raw left camera frame to the rectified one (identity when no
  /// remap is done). A point p in the raw frame is R * p in the rectified frame.
  const cv::Matx33d& rotation() const { return R_rect_raw_; }

  /// Rectifies a pair of images of the calibrated size. Returns false (and leaves the outputs
  /// untouched) when the sizes do not match the calibration.
  bool rectify(const cv::Mat& left, const cv::Mat& right, cv::Mat* left_out,
               cv::Mat* right_out) const;

 private:
  bool identity_ = true;
  StereoGeometry geometry_;
  cv::Matx33d R_rect_raw_ = cv::Matx33d::eye();
  cv::Mat map_left_x_, map_left_y_, map_right_x_, map_right_y_;
};

}  // namespace gridwalk::stereo
