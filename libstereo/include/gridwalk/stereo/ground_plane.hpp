#pragma once
/// @file
/// The floor under a stereo camera, from one pair: where a sequence's poses are in a camera's
/// frame (KITTI), this places that camera in a world whose floor is z = 0.

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "gridwalk/core/status.hpp"
#include "gridwalk/stereo/calibration.hpp"

namespace gridwalk::stereo {

struct GroundPlaneOptions {
  double depth_near_m = 3.0;  //!< points considered: depths in [near, far] ...
  double depth_far_m = 25.0;
  double max_tilt_deg = 20.0;  //!< ... on planes within this of the camera's "down" (+y)
  double inlier_m = 0.05;      //!< RANSAC inlier distance
  int iterations = 400;        //!< RANSAC draws (fixed seed: the same answer every run)
  int min_inliers = 500;
};

struct GroundPlane {
  Eigen::Vector3d normal_C = Eigen::Vector3d::Zero();  //!< unit, pointing up (to the camera)
  double height_m = 0;  //!< the rectified left camera's distance to the plane
  int inliers = 0;
  double pitch_deg = 0;  //!< the camera's optical axis above (+) / below (-) the plane
  double roll_deg = 0;   //!< the camera's x axis' tilt about its optical axis
  /// The rectified left camera C in a world W with the plane at z = 0, the camera's optical axis
  /// projected on the plane along +x, y left, z up.
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();
};

/// RANSAC over OpenCV's StereoSGBM points of the lower half of the rectified pair's middle columns
/// (the floor ahead), then least-squares refits of the inliers. An error when no plane within
/// max_tilt_deg has min_inliers points.
/// @throws InputError on a bad calibration or options.
Status fit_ground_plane(const StereoCalibration& calibration, const cv::Mat& left,
                        const cv::Mat& right, const GroundPlaneOptions& options, GroundPlane* out);

}  // namespace gridwalk::stereo
