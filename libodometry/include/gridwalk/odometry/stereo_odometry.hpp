#pragma once
/// @file
/// Stereo visual odometry: the left camera's motion from rectified stereo pairs alone.
///
/// Per frame: FAST corners bucketed over the image, matched into the right image along the row
/// (pyramidal KLT, checked back), tracked from the previous left image (KLT from the motion
/// model's prediction, checked back), the pose by PnP with RANSAC against the landmarks they
/// track, refined with the landmarks by a bundle adjustment over a sliding window of frames
/// (Ceres; stereo reprojection residuals with a Huber loss), which also estimates a constant
/// offset of the measured disparities (a rectification's residual bias: measured = true + b).
/// A frame that cannot be tracked takes the constant-velocity prediction, is reported, and the
/// landmarks start again from its stereo.
///
/// Frames: camera C with x right, y down, z forward; poses are of the left camera in the first
/// frame's left camera frame (KITTI's convention), X_0C.

#include <Eigen/Geometry>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "gridwalk/stereo/calibration.hpp"

namespace gridwalk::odometry {

struct OdometryOptions {
  int max_features = 900;       //!< corners tracked at most [count]
  int grid_cols = 12;           //!< buckets across the image
  int grid_rows = 4;            //!< buckets down it
  int fast_threshold = 10;      //!< FAST's intensity threshold [grey levels]
  int min_feature_distance_px = 10;  //!< new corners this far from tracked ones [px]
  int klt_window_px = 15;       //!< KLT window side [px]
  int klt_levels = 4;           //!< pyramid levels (stereo disparities up to about 150 px)
  double max_row_error_px = 1.0;     //!< a stereo match's row difference (rectified) [px]
  double max_track_error_px = 1.0;   //!< forward-backward KLT disagreement [px]
  double min_depth_m = 0.3;     //!< stereo points nearer or farther are not used [m]
  double max_depth_m = 80.0;
  double ransac_threshold_px = 1.5;  //!< PnP inlier reprojection error [px]
  int ransac_iterations = 100;
  int min_inliers = 25;         //!< fewer: the frame is lost
  int window = 5;               //!< frames in the bundle adjustment
  int ba_iterations = 5;        //!< Levenberg-Marquardt iterations a frame
  int ba_landmarks = 300;       //!< landmarks in the adjustment at most (the longest tracked)
  double huber_px = 1.0;        //!< robust loss scale [px]
  bool estimate_disparity_offset = true;
  double initial_disparity_offset_px = 0;  //!< where the estimate starts (a rig's known bias) [px]
  double disparity_offset_prior_px = 0.5;  //!< its prior's standard deviation [px]
  int threads = 1;
  /// @throws InputError naming every bad field.
  void validate() const;
};

/// What one frame gave.
struct OdometryFrame {
  bool tracked = false;  //!< false: lost, the pose is the constant-velocity prediction
  std::string note;      //!< why it was lost, and how it went on
  Eigen::Isometry3d X_0C = Eigen::Isometry3d::Identity();  //!< camera in the first camera
  /// Covariance of the pose from the frame's inliers (1 px reprojection noise): a perturbation
  /// (rx, ry, rz, tx, ty, tz) of the camera in its own frame [rad^2, m^2].
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();
  int tracked_points = 0;   //!< landmarks followed from the previous frame
  int inliers = 0;          //!< PnP inliers
  int stereo_points = 0;    //!< corners matched into the right image
  double ms = 0;            //!< the work of the frame [ms]
};

/// The incremental estimator: feed rectified pairs in order.
class StereoOdometry {
 public:
  /// @throws InputError on a bad geometry or options.
  StereoOdometry(const stereo::StereoGeometry& rectified, const OdometryOptions& options);
  ~StereoOdometry();
  StereoOdometry(StereoOdometry&&) noexcept;
  StereoOdometry& operator=(StereoOdometry&&) noexcept;

  /// One rectified pair (8-bit grey, the geometry's size). A frame of another size is lost with
  /// a note (the estimate goes on from the prediction).
  OdometryFrame track(const cv::Mat& left, const cv::Mat& right);
  /// The disparity offset the adjustment estimates [px] (measured = true + b).
  double disparity_offset_px() const;
  int frames() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace gridwalk::odometry
