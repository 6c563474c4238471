#include "gridwalk/odometry/trajectory.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "gridwalk/core/clock.hpp"
#include "gridwalk/core/error.hpp"
#include "gridwalk/stereo/image_io.hpp"

namespace gridwalk::odometry {
namespace {

double rotation_angle(const Eigen::Matrix3d& R) {
  return std::acos(std::clamp((R.trace() - 1) / 2, -1.0, 1.0));
}

}  // namespace

std::vector<double> segment_lengths(double path_length_m) {
  std::vector<double> out;
  if (path_length_m >= 200) {
    for (double l = 100; l <= 800; l += 100)
      if (l < path_length_m) out.push_back(l);
  } else {
    for (double l = 10; l <= 40; l += 10)
      if (l < path_length_m) out.push_back(l);
  }
  return out;
}

TrajectoryErrors trajectory_errors(const std::vector<Eigen::Isometry3d>& est,
                                   const std::vector<Eigen::Isometry3d>& gt,
                                   const std::vector<double>& lengths) {
  if (est.size() != gt.size() || est.size() < 2)
    throw InputError("trajectory errors: " + std::to_string(est.size()) + " estimated and " +
                     std::to_string(gt.size()) + " true poses (expected the same, at least 2)");
  TrajectoryErrors e;
  e.lengths_m = lengths;
  const std::size_t n = gt.size();
  std::vector<double> dist(n, 0);
  for (std::size_t i = 1; i < n; ++i)
    dist[i] = dist[i - 1] + (gt[i].translation() - gt[i - 1].translation()).norm();
  e.path_length_m = dist.back();
  // The devkit's relative errors.
  double t_sum = 0, r_sum = 0;
  for (std::size_t first = 0; first < n; ++first) {
    for (const double L : lengths) {
      std::size_t last = first;
      while (last < n && dist[last] < dist[first] + L) ++last;
      if (last >= n) continue;
      const Eigen::Isometry3d d_gt = gt[first].inverse() * gt[last];
      const Eigen::Isometry3d d_est = est[first].inverse() * est[last];
      const Eigen::Isometry3d err = d_est.inverse() * d_gt;
      t_sum += err.translation().norm() / L;
      r_sum += rotation_angle(err.linear()) / L;
      ++e.segments;
    }
  }
  if (e.segments > 0) {
    e.translational_error_pct = 100 * t_sum / e.segments;
    e.rotational_error_deg_per_m = r_sum / e.segments * 180 / M_PI;
  }
  // ATE after the best rigid alignment (no scale).
  Eigen::Matrix3Xd a(3, n), b(3, n);
  for (std::size_t i = 0; i < n; ++i) {
    a.col(static_cast<Eigen::Index>(i)) = est[i].translation();
    b.col(static_cast<Eigen::Index>(i)) = gt[i].translation();
  }
  const Eigen::Matrix4d T = Eigen::umeyama(a, b, false);
  double sq = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d p = T.topLeftCorner<3, 3>() * a.col(static_cast<Eigen::Index>(i)) +
                              T.topRightCorner<3, 1>();
    sq += (p - b.col(static_cast<Eigen::Index>(i))).squaredNorm();
  }
  e.ate_rmse_m = std::sqrt(sq / static_cast<double>(n));
  e.final_position_error_m = (est.back().translation() - gt.back().translation()).norm();
  return e;
}

DatasetOdometry run_odometry(const stereo::StereoDataset& d, const OdometryOptions& o,
                             const std::function<void(std::size_t, std::size_t)>& progress,
                             const std::function<bool()>& interrupted) {
  const stereo::Rectifier rectifier(d.calibration);
  StereoOdometry vo(rectifier.geometry(), o);
  DatasetOdometry r;
  for (std::size_t i = 0; i < d.size(); ++i) {
    if (interrupted && interrupted()) {
      r.interrupted = true;
      break;
    }
    const stereo::DatasetFrame& f = d.frames[i];
    cv::Mat1b left, right;
    std::string problem = f.problem;
    if (problem.empty()) {
      try {
        left = stereo::read_grey_image(f.left_path);
        right = stereo::read_grey_image(f.right_path);
      } catch (const InputError& e) {
        problem = e.what();
      }
    }
    const double t0 = now_ms();
    OdometryFrame out;
    if (!problem.empty()) {
      out = vo.track(cv::Mat1b(), cv::Mat1b());  // lost: the prediction
      out.note = problem + "; " + out.note;
    } else {
      cv::Mat l, rr;
      if (!rectifier.rectify(left, right, &l, &rr)) {
        out = vo.track(cv::Mat1b(), cv::Mat1b());  // lost: the prediction
        const cv::Size c = d.calibration.image_size;
        out.note = f.left_path + ": the pair is " + std::to_string(left.cols) + "x" +
                   std::to_string(left.rows) + " and " + std::to_string(right.cols) + "x" +
                   std::to_string(right.rows) + "; the calibration is for " +
                   std::to_string(c.width) + "x" + std::to_string(c.height) +
                   " (the constant-velocity prediction)";
      } else {
        out = vo.track(l, rr);
      }
    }
    r.ms.push_back(now_ms() - t0);
    if (!out.tracked) ++r.lost;
    r.frames.push_back(out);
    if (progress) progress(i + 1, d.size());
  }
  r.disparity_offset_px = vo.disparity_offset_px();
  return r;
}

}  // namespace gridwalk::odometry
