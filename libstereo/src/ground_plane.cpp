#include "gridwalk/stereo/ground_plane.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include <limits>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include "gridwalk/core/error.hpp"
#include "gridwalk/stereo/matcher.hpp"
#include "gridwalk/stereo/range_image.hpp"

namespace gridwalk::stereo {

Status fit_ground_plane(const StereoCalibration& calibration, const cv::Mat& left,
                        const cv::Mat& right, const GroundPlaneOptions& o, GroundPlane* out) {
  FieldErrors e;
  if (!(o.depth_near_m > 0) || !(o.depth_far_m > o.depth_near_m) || !std::isfinite(o.depth_far_m))
    e.add("depths", format_number(o.depth_near_m) + ":" + format_number(o.depth_far_m),
          "0 < near < far");
  if (!(o.inlier_m > 0)) e.add("inlier distance", format_number(o.inlier_m), "> 0");
  if (o.iterations < 1) e.add("iterations", std::to_string(o.iterations), ">= 1");
  e.throw_if_any("bad ground plane options");
  const Rectifier rect(calibration);
  cv::Mat l, r;
  if (!rect.rectify(left, right, &l, &r))
    return Status::error("images of another size than the calibration's");
  const StereoGeometry& g = rect.geometry();
  // OpenCV's semi-global matcher: its smoothness fills the floor's low texture (asphalt, carpet)
  // that window correlation leaves out, and the plane needs many points of it.
  const DisparityRange range = disparity_range_for_depths(g, o.depth_near_m, o.depth_far_m);
  const int block = 5;
  cv::Ptr<cv::StereoSGBM> sgbm =
      cv::StereoSGBM::create(range.min_disparity, range.num_disparities, block, 8 * block * block,
                             32 * block * block, 1, 0, 10, 100, 2);
  cv::Mat disparity16;
  cv::Mat lg = l, rg = r;
  if (lg.channels() == 3) cv::cvtColor(l, lg, cv::COLOR_BGR2GRAY);
  if (rg.channels() == 3) cv::cvtColor(r, rg, cv::COLOR_BGR2GRAY);
  sgbm->compute(lg, rg, disparity16);
  cv::Mat1f disparity(disparity16.size(), std::numeric_limits<float>::infinity());
  for (int y = 0; y < disparity.rows; ++y)
    for (int x = 0; x < disparity.cols; ++x) {
      const short v = disparity16.at<short>(y, x);
      if (v > (range.min_disparity - 1) * 16) disparity(y, x) = v / 16.0f;
    }
  const RangeImage points = disparity_to_range(disparity, g, o.depth_near_m, o.depth_far_m);
  // The lower half's middle half: the floor ahead (the sides hold kerbs, verges, walls).
  std::vector<Eigen::Vector3d> p;
  for (int y = static_cast<int>(g.left.cy_px) + 1; y < points.p_C.rows; ++y) {
    for (int x = points.p_C.cols / 4; x < 3 * points.p_C.cols / 4; x += 2) {
      const cv::Vec3f& q = points.p_C(y, x);
      if (std::isfinite(q[2])) p.emplace_back(q[0], q[1], q[2]);
    }
  }
  if (static_cast<int>(p.size()) < o.min_inliers)
    return Status::error("only " + std::to_string(p.size()) + " stereo points below the horizon");
  const double cos_tilt = std::cos(o.max_tilt_deg * M_PI / 180);
  std::mt19937 rng(1);
  std::uniform_int_distribution<std::size_t> pick(0, p.size() - 1);
  Eigen::Vector3d best_n = Eigen::Vector3d::Zero();
  double best_d = 0;
  int best_count = 0;
  for (int it = 0; it < o.iterations; ++it) {
    const Eigen::Vector3d& a = p[pick(rng)];
    const Eigen::Vector3d& b = p[pick(rng)];
    const Eigen::Vector3d& c = p[pick(rng)];
    Eigen::Vector3d n = (b - a).cross(c - a);
    if (!(n.norm() > 1e-9)) continue;
    n.normalize();
    if (n.y() > 0) n = -n;  // up is -y in the camera frame
    if (-n.y() < cos_tilt) continue;
    const double dd = -n.dot(a);
    int count = 0;
    for (const Eigen::Vector3d& q : p) count += std::abs(n.dot(q) + dd) < o.inlier_m;
    if (count > best_count) best_count = count, best_n = n, best_d = dd;
  }
  if (best_count < o.min_inliers)
    return Status::error("no floor: the best plane within " + format_number(o.max_tilt_deg) +
                         " deg of level has " + std::to_string(best_count) + " of " +
                         std::to_string(p.size()) + " points");
  // Least squares on the inliers (the normal: the direction of least spread), the inliers chosen
  // again with the refitted plane, three times.
  Eigen::Vector3d n = best_n, mean = Eigen::Vector3d::Zero();
  double plane_d = best_d;
  std::vector<const Eigen::Vector3d*> in;
  for (int round = 0; round < 3; ++round) {
    in.clear();
    mean.setZero();
    for (const Eigen::Vector3d& q : p)
      if (std::abs(n.dot(q) + plane_d) < o.inlier_m) in.push_back(&q), mean += q;
    if (static_cast<int>(in.size()) < o.min_inliers) break;
    mean /= static_cast<double>(in.size());
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (const Eigen::Vector3d* q : in) cov += (*q - mean) * (*q - mean).transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
    Eigen::Vector3d refit = eig.eigenvectors().col(0).normalized();
    if (refit.dot(n) < 0) refit = -refit;
    n = refit;
    plane_d = -n.dot(mean);
  }
  const double dist = -n.dot(mean);  // n . p + dist = 0 on the plane; the camera is at 0
  GroundPlane gp;
  gp.normal_C = n;
  gp.height_m = dist;
  gp.inliers = static_cast<int>(in.size());
  // World axes in the camera frame: z up = n, x = the optical axis on the plane, y = z cross x.
  const Eigen::Vector3d ez(0, 0, 1);
  const Eigen::Vector3d wx = (ez - ez.dot(n) * n).normalized();
  const Eigen::Vector3d wy = n.cross(wx);
  Eigen::Matrix3d R_CW;
  R_CW.col(0) = wx;
  R_CW.col(1) = wy;
  R_CW.col(2) = n;
  gp.X_WC.linear() = R_CW.transpose();
  gp.X_WC.translation() = Eigen::Vector3d(0, 0, dist);
  gp.pitch_deg = std::asin(std::clamp(ez.dot(n), -1.0, 1.0)) * 180 / M_PI;
  gp.roll_deg = std::asin(std::clamp(Eigen::Vector3d(1, 0, 0).dot(n), -1.0, 1.0)) * 180 / M_PI;
  *out = gp;
  return Status::ok();
}

}  // namespace gridwalk::stereo
