#pragma once
/// @file
/// A trajectory against the ground truth, and the estimator run over a dataset.
///
/// Errors as the KITTI odometry devkit computes them: for every first frame and every segment
/// length L, the frame where the true path has gone L further; the relative pose error between
/// the two frames, its translation over L (in %) and its rotation angle over L (deg/m), averaged
/// over all segments. The devkit's lengths are 100 to 800 m; a shorter sequence takes 10, 20, 30
/// and 40 m (those under its length), and every frame is a first frame (the devkit takes every
/// tenth). ATE: the RMSE of the positions after the rigid motion (no scale) that aligns them best
/// (Umeyama / Horn).

#include <Eigen/Geometry>
#include <functional>
#include <string>
#include <vector>

#include "gridwalk/odometry/stereo_odometry.hpp"
#include "gridwalk/stereo/dataset.hpp"

namespace gridwalk::odometry {

struct TrajectoryErrors {
  double ate_rmse_m = 0;
  double translational_error_pct = 0;
  double rotational_error_deg_per_m = 0;
  double final_position_error_m = 0;  //!< the last frame's position, unaligned [m]
  double path_length_m = 0;           //!< of the ground truth
  int segments = 0;                   //!< (first frame, length) pairs averaged
  std::vector<double> lengths_m;
};

/// The segment lengths for a path of this length (see the file's comment).
std::vector<double> segment_lengths(double path_length_m);

/// `estimate` and `truth`: the same frames' camera poses in one frame (the first camera's).
/// @throws InputError when the counts differ or there are fewer than two.
TrajectoryErrors trajectory_errors(const std::vector<Eigen::Isometry3d>& estimate,
                                   const std::vector<Eigen::Isometry3d>& truth,
                                   const std::vector<double>& lengths_m);

struct DatasetOdometry {
  std::vector<OdometryFrame> frames;  //!< one a frame of the dataset
  std::vector<double> ms;             //!< the work of each frame, rectification included [ms]
  int lost = 0;
  double disparity_offset_px = 0;
  bool interrupted = false;
};

/// The estimator over a dataset's frames (read, rectified, tracked); a frame that cannot be read
/// is lost with its reason (the estimate goes on). @throws InputError on a bad calibration.
DatasetOdometry run_odometry(const stereo::StereoDataset& dataset, const OdometryOptions& options,
                             const std::function<void(std::size_t, std::size_t)>& progress = {},
                             const std::function<bool()>& interrupted = {});

}  // namespace gridwalk::odometry
