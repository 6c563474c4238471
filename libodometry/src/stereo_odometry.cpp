#include "gridwalk/odometry/stereo_odometry.hpp"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <limits>
#include <map>
#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "gridwalk/core/clock.hpp"
#include "gridwalk/core/error.hpp"

namespace gridwalk::odometry {
namespace {

// A pose of the world (the first camera) in a camera, as Ceres takes it: angle-axis, translation.
struct PoseBlock {
  double q[6];
};

PoseBlock to_block(const Eigen::Isometry3d& X_C0) {
  PoseBlock b;
  const Eigen::AngleAxisd aa(X_C0.linear());
  const Eigen::Vector3d v = aa.axis() * aa.angle();
  for (int i = 0; i < 3; ++i) b.q[i] = v[i], b.q[3 + i] = X_C0.translation()[i];
  return b;
}

Eigen::Isometry3d from_block(const PoseBlock& b) {
  const Eigen::Vector3d v(b.q[0], b.q[1], b.q[2]);
  const double angle = v.norm();
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  if (angle > 1e-15) X.linear() = Eigen::AngleAxisd(angle, v / angle).toRotationMatrix();
  X.translation() = Eigen::Vector3d(b.q[3], b.q[4], b.q[5]);
  return X;
}

// The left image's reprojection of a landmark (2 residuals).
struct MonoResidual {
  double u, v, f, cx, cy;
  template <typename T>
  bool operator()(const T* pose, const T* point, T* r) const {
    T p[3];
    ceres::AngleAxisRotatePoint(pose, point, p);
    p[0] += pose[3], p[1] += pose[4], p[2] += pose[5];
    if (p[2] < T(1e-3)) p[2] = T(1e-3);
    const T iz = T(1) / p[2];
    r[0] = T(f) * p[0] * iz + T(cx) - T(u);
    r[1] = T(f) * p[1] * iz + T(cy) - T(v);
    return true;
  }
};

// Both images' (3 residuals): the right column through the disparity, with its offset b.
struct StereoResidual {
  double u, v, ur, f, cx, cy, fB, doffs;
  template <typename T>
  bool operator()(const T* pose, const T* point, const T* b, T* r) const {
    T p[3];
    ceres::AngleAxisRotatePoint(pose, point, p);
    p[0] += pose[3], p[1] += pose[4], p[2] += pose[5];
    if (p[2] < T(1e-3)) p[2] = T(1e-3);
    const T iz = T(1) / p[2];
    const T ul = T(f) * p[0] * iz + T(cx);
    r[0] = ul - T(u);
    r[1] = T(f) * p[1] * iz + T(cy) - T(v);
    const T d = T(fB) * iz - T(doffs) + b[0];  // the measured disparity
    r[2] = (ul - d) - T(ur);
    return true;
  }
};

struct OffsetPrior {
  double mean, sigma;
  template <typename T>
  bool operator()(const T* b, T* r) const {
    r[0] = (b[0] - T(mean)) / T(sigma);
    return true;
  }
};

}  // namespace

void OdometryOptions::validate() const {
  FieldErrors e;
  if (max_features < 20 || max_features > 20000)
    e.add("max-features", std::to_string(max_features), "20 to 20000");
  if (grid_cols < 1 || grid_rows < 1 || grid_cols > 100 || grid_rows > 100)
    e.add("grid", std::to_string(grid_cols) + "x" + std::to_string(grid_rows), "1 to 100 each");
  if (fast_threshold < 1 || fast_threshold > 200)
    e.add("fast-threshold", std::to_string(fast_threshold), "1 to 200");
  if (klt_window_px < 5 || klt_window_px % 2 == 0)
    e.add("klt-window", std::to_string(klt_window_px), "an odd number >= 5");
  if (klt_levels < 0 || klt_levels > 8) e.add("klt-levels", std::to_string(klt_levels), "0 to 8");
  if (!(max_row_error_px > 0)) e.add("max-row-error", format_number(max_row_error_px), "> 0 px");
  if (!(max_track_error_px > 0))
    e.add("max-track-error", format_number(max_track_error_px), "> 0 px");
  if (!(min_depth_m > 0) || !(max_depth_m > min_depth_m))
    e.add("depths", format_number(min_depth_m) + ":" + format_number(max_depth_m), "0 < min < max");
  if (!(ransac_threshold_px > 0))
    e.add("ransac-threshold", format_number(ransac_threshold_px), "> 0 px");
  if (ransac_iterations < 1) e.add("ransac-iterations", std::to_string(ransac_iterations), ">= 1");
  if (min_inliers < 6) e.add("min-inliers", std::to_string(min_inliers), ">= 6");
  if (window < 2 || window > 50) e.add("window", std::to_string(window), "2 to 50 frames");
  if (ba_iterations < 0 || ba_iterations > 100)
    e.add("ba-iterations", std::to_string(ba_iterations), "0 to 100");
  if (ba_landmarks < 10) e.add("ba-landmarks", std::to_string(ba_landmarks), ">= 10");
  if (!(huber_px > 0)) e.add("huber", format_number(huber_px), "> 0 px");
  if (!std::isfinite(initial_disparity_offset_px) || std::abs(initial_disparity_offset_px) > 10)
    e.add("initial-disparity-offset", format_number(initial_disparity_offset_px), "-10 to 10 px");
  if (!(disparity_offset_prior_px > 0))
    e.add("disparity-offset-prior", format_number(disparity_offset_prior_px), "> 0 px");
  if (threads < 1 || threads > 64) e.add("threads", std::to_string(threads), "1 to 64");
  e.throw_if_any("bad odometry options");
}

struct StereoOdometry::Impl {
  stereo::StereoGeometry g;
  OdometryOptions o;
  struct Landmark {
    Eigen::Vector3d p_0;  // in the first camera's frame
    int seen = 0;
  };
  struct Observation {
    int landmark;
    double u, v, ur;  // ur NaN: the left image only
  };
  struct Frame {
    Eigen::Isometry3d X_C0;  // the first camera's frame in this camera's
    std::vector<Observation> obs;
  };
  std::vector<Landmark> landmarks;
  std::vector<int> track_ids;  // landmarks seen in the last frame, and where
  std::vector<cv::Point2f> track_pts;
  std::vector<cv::Mat> prev_pyramid;
  std::deque<Frame> window;
  Eigen::Isometry3d X_C0_last = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d velocity = Eigen::Isometry3d::Identity();  // last frame in the one before
  double offset = 0;
  int frames = 0;

  cv::Matx33d K() const {
    return cv::Matx33d(g.left.fx_px, 0, g.left.cx_px, 0, g.left.fx_px, g.left.cy_px, 0, 0, 1);
  }

  // Corners to add where the tracked ones leave room, strongest first in each bucket.
  std::vector<cv::Point2f> detect(const cv::Mat& image,
                                  const std::vector<cv::Point2f>& have) const {
    const int want = o.max_features - static_cast<int>(have.size());
    if (want <= 0) return {};
    std::vector<cv::KeyPoint> kp;
    cv::FAST(image, kp, o.fast_threshold, true);
    const int W = image.cols, H = image.rows;
    const int border = o.klt_window_px / 2 + 2;
    // Occupancy of the tracked points, in cells of min_feature_distance.
    const int cell = std::max(1, o.min_feature_distance_px);
    const int gw = W / cell + 1, gh = H / cell + 1;
    std::vector<char> taken(static_cast<std::size_t>(gw * gh), 0);
    auto mark = [&](const cv::Point2f& p) {
      const int cx = static_cast<int>(p.x) / cell, cy = static_cast<int>(p.y) / cell;
      for (int y = std::max(0, cy - 1); y <= std::min(gh - 1, cy + 1); ++y)
        for (int x = std::max(0, cx - 1); x <= std::min(gw - 1, cx + 1); ++x)
          taken[static_cast<std::size_t>(y * gw + x)] = 1;
    };
    for (const cv::Point2f& p : have) mark(p);
    // Buckets: each keeps its strongest corners, up to an equal share.
    const int nb = o.grid_cols * o.grid_rows;
    std::vector<std::vector<const cv::KeyPoint*>> bucket(static_cast<std::size_t>(nb));
    for (const cv::KeyPoint& k : kp) {
      if (k.pt.x < border || k.pt.y < border || k.pt.x >= W - border || k.pt.y >= H - border)
        continue;
      const int bx = std::min(o.grid_cols - 1, static_cast<int>(k.pt.x * o.grid_cols / W));
      const int by = std::min(o.grid_rows - 1, static_cast<int>(k.pt.y * o.grid_rows / H));
      bucket[static_cast<std::size_t>(by * o.grid_cols + bx)].push_back(&k);
    }
    std::vector<int> have_in(static_cast<std::size_t>(nb), 0);
    for (const cv::Point2f& p : have) {
      const int bx = std::clamp(static_cast<int>(p.x * o.grid_cols / W), 0, o.grid_cols - 1);
      const int by = std::clamp(static_cast<int>(p.y * o.grid_rows / H), 0, o.grid_rows - 1);
      ++have_in[static_cast<std::size_t>(by * o.grid_cols + bx)];
    }
    const int share = std::max(1, o.max_features / nb);
    std::vector<cv::Point2f> out;
    for (int b = 0; b < nb; ++b) {
      auto& v = bucket[static_cast<std::size_t>(b)];
      std::sort(v.begin(), v.end(), [](const cv::KeyPoint* a, const cv::KeyPoint* c) {
        return a->response > c->response;
      });
      int room = share - have_in[static_cast<std::size_t>(b)];
      for (const cv::KeyPoint* k : v) {
        if (room <= 0 || static_cast<int>(out.size()) >= want) break;
        const int cx = static_cast<int>(k->pt.x) / cell, cy = static_cast<int>(k->pt.y) / cell;
        if (taken[static_cast<std::size_t>(cy * gw + cx)]) continue;
        out.push_back(k->pt);
        mark(k->pt);
        --room;
      }
    }
    return out;
  }

  // KLT from pyramid a to b, checked back to a: valid[i] when found both ways within the error.
  void klt(const std::vector<cv::Mat>& a, const std::vector<cv::Mat>& b,
           const std::vector<cv::Point2f>& from, std::vector<cv::Point2f>* to,
           std::vector<char>* valid) const {
    valid->assign(from.size(), 0);
    if (from.empty()) return;
    const cv::Size win(o.klt_window_px, o.klt_window_px);
    const cv::TermCriteria term(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 20, 0.03);
    std::vector<unsigned char> st1, st2;
    std::vector<float> err;
    cv::calcOpticalFlowPyrLK(a, b, from, *to, st1, err, win, o.klt_levels, term,
                             cv::OPTFLOW_USE_INITIAL_FLOW);
    std::vector<cv::Point2f> back = from;
    cv::calcOpticalFlowPyrLK(b, a, *to, back, st2, err, win, o.klt_levels, term,
                             cv::OPTFLOW_USE_INITIAL_FLOW);
    const float W = static_cast<float>(g.left.width_px), H = static_cast<float>(g.left.height_px);
    for (std::size_t i = 0; i < from.size(); ++i) {
      const cv::Point2f& p = (*to)[i];
      (*valid)[i] = st1[i] && st2[i] && cv::norm(back[i] - from[i]) <= o.max_track_error_px &&
                    p.x >= 0 && p.y >= 0 && p.x < W && p.y < H;
    }
  }

  // Depth of a measured disparity (its offset removed) [m]; 0 when unusable.
  double depth_of(double disparity) const {
    const double d = disparity - offset + g.doffs_px;
    if (!(d > 0)) return 0;
    const double z = g.left.fx_px * g.baseline_m / d;
    return z >= o.min_depth_m && z <= o.max_depth_m ? z : 0;
  }

  // The adjustment over the window: poses (but the oldest), landmarks, the disparity offset.
  void adjust() {
    if (window.size() < 2 || o.ba_iterations == 0) return;
    // Landmarks seen at least twice in the window, the most seen first.
    std::map<int, int> count;
    for (const Frame& f : window)
      for (const Observation& ob : f.obs) ++count[ob.landmark];
    std::vector<std::pair<int, int>> order;
    for (const auto& [id, n] : count)
      if (n >= 2) order.emplace_back(-n, id);
    std::sort(order.begin(), order.end());
    if (order.size() > static_cast<std::size_t>(o.ba_landmarks))
      order.resize(static_cast<std::size_t>(o.ba_landmarks));
    if (order.size() < 10) return;
    std::map<int, Eigen::Vector3d> points;
    for (const auto& [n, id] : order) points[id] = landmarks[static_cast<std::size_t>(id)].p_0;
    std::vector<PoseBlock> poses;
    for (const Frame& f : window) poses.push_back(to_block(f.X_C0));
    double b = offset;
    ceres::Problem problem;
    ceres::LossFunction* loss = new ceres::HuberLoss(o.huber_px);
    const double fB = g.left.fx_px * g.baseline_m;
    for (std::size_t fi = 0; fi < window.size(); ++fi) {
      for (const Observation& ob : window[fi].obs) {
        auto it = points.find(ob.landmark);
        if (it == points.end()) continue;
        if (std::isfinite(ob.ur)) {
          auto* cost =
              new ceres::AutoDiffCostFunction<StereoResidual, 3, 6, 3, 1>(new StereoResidual{
                  ob.u, ob.v, ob.ur, g.left.fx_px, g.left.cx_px, g.left.cy_px, fB, g.doffs_px});
          problem.AddResidualBlock(cost, loss, poses[fi].q, it->second.data(), &b);
        } else {
          auto* cost = new ceres::AutoDiffCostFunction<MonoResidual, 2, 6, 3>(
              new MonoResidual{ob.u, ob.v, g.left.fx_px, g.left.cx_px, g.left.cy_px});
          problem.AddResidualBlock(cost, loss, poses[fi].q, it->second.data());
        }
      }
    }
    if (!problem.HasParameterBlock(poses[0].q)) return;
    problem.SetParameterBlockConstant(poses[0].q);
    if (problem.HasParameterBlock(&b)) {
      if (o.estimate_disparity_offset) {
        problem.AddResidualBlock(new ceres::AutoDiffCostFunction<OffsetPrior, 1, 1>(new OffsetPrior{
                                     o.initial_disparity_offset_px, o.disparity_offset_prior_px}),
                                 nullptr, &b);
      } else {
        problem.SetParameterBlockConstant(&b);
      }
    }
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::DENSE_SCHUR;
    so.max_num_iterations = o.ba_iterations;
    so.num_threads = o.threads;
    so.logging_type = ceres::SILENT;
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    if (!summary.IsSolutionUsable()) return;
    for (std::size_t fi = 1; fi < window.size(); ++fi) window[fi].X_C0 = from_block(poses[fi]);
    for (const auto& [id, p] : points) landmarks[static_cast<std::size_t>(id)].p_0 = p;
    if (std::isfinite(b)) offset = b;
  }

  // The pose's covariance from the frame's observations (1 px noise), in the camera's frame.
  Eigen::Matrix<double, 6, 6> covariance(const Frame& f) const {
    Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
    for (const Observation& ob : f.obs) {
      const Eigen::Vector3d p = f.X_C0 * landmarks[static_cast<std::size_t>(ob.landmark)].p_0;
      if (p.z() < 1e-3) continue;
      const double iz = 1 / p.z(), fz = g.left.fx_px * iz;
      Eigen::Matrix<double, 2, 3> du;
      du << fz, 0, -fz * p.x() * iz, 0, fz, -fz * p.y() * iz;
      Eigen::Matrix<double, 3, 6> dp;  // a perturbation (rotation, translation) of the camera
      dp.leftCols<3>() << 0, p.z(), -p.y(), -p.z(), 0, p.x(), p.y(), -p.x(), 0;
      dp.rightCols<3>() = -Eigen::Matrix3d::Identity();
      const Eigen::Matrix<double, 2, 6> J = du * dp;
      H += J.transpose() * J;
    }
    const Eigen::FullPivLU<Eigen::Matrix<double, 6, 6>> lu(H);
    if (!lu.isInvertible()) return Eigen::Matrix<double, 6, 6>::Identity() * 1e6;
    return lu.inverse();
  }
};

StereoOdometry::StereoOdometry(const stereo::StereoGeometry& rectified,
                               const OdometryOptions& options)
    : impl_(std::make_unique<Impl>()) {
  options.validate();
  FieldErrors e;
  if (!(rectified.left.fx_px > 0))
    e.add("focal length", format_number(rectified.left.fx_px), "> 0 px");
  if (!(rectified.baseline_m > 0)) e.add("baseline", format_number(rectified.baseline_m), "> 0 m");
  if (rectified.left.width_px < 32 || rectified.left.height_px < 32)
    e.add("image size",
          std::to_string(rectified.left.width_px) + "x" + std::to_string(rectified.left.height_px),
          "at least 32x32");
  e.throw_if_any("bad stereo geometry for odometry");
  impl_->g = rectified;
  impl_->o = options;
  impl_->offset = options.initial_disparity_offset_px;
}

StereoOdometry::~StereoOdometry() = default;
StereoOdometry::StereoOdometry(StereoOdometry&&) noexcept = default;
StereoOdometry& StereoOdometry::operator=(StereoOdometry&&) noexcept = default;

double StereoOdometry::disparity_offset_px() const { return impl_->offset; }
int StereoOdometry::frames() const { return impl_->frames; }

OdometryFrame StereoOdometry::track(const cv::Mat& left_in, const cv::Mat& right_in) {
  Impl& m = *impl_;
  const OdometryOptions& o = m.o;
  const double t0 = now_ms();
  OdometryFrame out;
  const Eigen::Isometry3d predicted = m.velocity * m.X_C0_last;  // constant velocity
  auto lost = [&](const std::string& why) {
    out.tracked = false;
    out.note = why;
    m.X_C0_last = predicted;
    m.window.clear();
    m.track_ids.clear();
    m.track_pts.clear();
    m.prev_pyramid.clear();
    out.X_0C = predicted.inverse();
    ++m.frames;
    out.ms = now_ms() - t0;
    return out;
  };
  if (left_in.size() != stereo::image_size(m.g) || right_in.size() != stereo::image_size(m.g)) {
    return lost("the pair is " + std::to_string(left_in.cols) + "x" + std::to_string(left_in.rows) +
                " and " + std::to_string(right_in.cols) + "x" + std::to_string(right_in.rows) +
                "; the geometry is for " + std::to_string(m.g.left.width_px) + "x" +
                std::to_string(m.g.left.height_px));
  }
  cv::Mat left = left_in, right = right_in;
  if (left.channels() == 3) cv::cvtColor(left_in, left, cv::COLOR_BGR2GRAY);
  if (right.channels() == 3) cv::cvtColor(right_in, right, cv::COLOR_BGR2GRAY);
  if (left.type() != CV_8U || right.type() != CV_8U)
    return lost("the pair is not 8-bit grey or colour");
  const cv::Size win(o.klt_window_px, o.klt_window_px);
  std::vector<cv::Mat> lp, rp;
  cv::buildOpticalFlowPyramid(left, lp, win, o.klt_levels);
  cv::buildOpticalFlowPyramid(right, rp, win, o.klt_levels);

  // 1. Follow the landmarks of the last frame, from where the prediction puts them.
  Eigen::Isometry3d X_C0 = predicted;
  std::vector<int> ids;
  std::vector<cv::Point2f> pts;
  bool tracked = false;
  const bool first = m.frames == 0;
  if (!m.track_pts.empty() && !m.prev_pyramid.empty()) {
    std::vector<cv::Point2f> guess = m.track_pts;
    for (std::size_t i = 0; i < guess.size(); ++i) {
      const Eigen::Vector3d p =
          predicted * m.landmarks[static_cast<std::size_t>(m.track_ids[i])].p_0;
      if (p.z() > 0.1) {
        const cv::Point2f q(static_cast<float>(m.g.left.fx_px * p.x() / p.z() + m.g.left.cx_px),
                            static_cast<float>(m.g.left.fx_px * p.y() / p.z() + m.g.left.cy_px));
        if (q.x >= 0 && q.y >= 0 && q.x < left.cols && q.y < left.rows) guess[i] = q;
      }
    }
    std::vector<char> ok;
    m.klt(m.prev_pyramid, lp, m.track_pts, &guess, &ok);
    std::vector<cv::Point3d> object;
    std::vector<cv::Point2d> image;
    std::vector<int> cand_ids;
    std::vector<cv::Point2f> cand_pts;
    for (std::size_t i = 0; i < ok.size(); ++i) {
      if (!ok[i]) continue;
      const Eigen::Vector3d& p = m.landmarks[static_cast<std::size_t>(m.track_ids[i])].p_0;
      object.emplace_back(p.x(), p.y(), p.z());
      image.emplace_back(guess[i].x, guess[i].y);
      cand_ids.push_back(m.track_ids[i]);
      cand_pts.push_back(guess[i]);
    }
    out.tracked_points = static_cast<int>(object.size());
    if (static_cast<int>(object.size()) >= o.min_inliers) {
      cv::Mat rvec, tvec;
      {
        const Eigen::AngleAxisd aa(predicted.linear());
        const Eigen::Vector3d v = aa.axis() * aa.angle();
        rvec = (cv::Mat_<double>(3, 1) << v.x(), v.y(), v.z());
        tvec = (cv::Mat_<double>(3, 1) << predicted.translation().x(), predicted.translation().y(),
                predicted.translation().z());
      }
      std::vector<int> inliers;
      const bool solved = cv::solvePnPRansac(
          object, image, m.K(), cv::noArray(), rvec, tvec, true, o.ransac_iterations,
          static_cast<float>(o.ransac_threshold_px), 0.999, inliers, cv::SOLVEPNP_ITERATIVE);
      out.inliers = static_cast<int>(inliers.size());
      if (solved && out.inliers >= o.min_inliers) {
        tracked = true;
        const Eigen::Vector3d v(rvec.at<double>(0), rvec.at<double>(1), rvec.at<double>(2));
        X_C0 = Eigen::Isometry3d::Identity();
        if (v.norm() > 1e-15)
          X_C0.linear() = Eigen::AngleAxisd(v.norm(), v / v.norm()).toRotationMatrix();
        X_C0.translation() =
            Eigen::Vector3d(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));
        for (const int i : inliers) {
          ids.push_back(cand_ids[static_cast<std::size_t>(i)]);
          pts.push_back(cand_pts[static_cast<std::size_t>(i)]);
        }
      }
    }
  }
  if (!first && !tracked) {
    out.note = m.track_pts.empty()
                   ? "no landmarks to follow (the last frame had none); started again here"
                   : "tracking lost (" + std::to_string(out.tracked_points) + " followed, " +
                         std::to_string(out.inliers) + " inliers, " +
                         std::to_string(o.min_inliers) +
                         " needed): the constant-velocity prediction, landmarks started again";
    m.window.clear();
  }

  // 2. Stereo: the followed landmarks and new corners into the right image along the row.
  const std::vector<cv::Point2f> fresh = m.detect(left, pts);
  std::vector<cv::Point2f> all = pts;
  all.insert(all.end(), fresh.begin(), fresh.end());
  std::vector<cv::Point2f> right_pts = all;
  double typical = 0;  // the followed landmarks' median disparity guides the new ones
  {
    std::vector<double> d;
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const Eigen::Vector3d p = X_C0 * m.landmarks[static_cast<std::size_t>(ids[i])].p_0;
      if (p.z() > 0.1) {
        const double disp = m.g.left.fx_px * m.g.baseline_m / p.z() - m.g.doffs_px + m.offset;
        right_pts[i].x = static_cast<float>(pts[i].x - disp);
        d.push_back(disp);
      }
    }
    if (!d.empty()) {
      std::nth_element(d.begin(), d.begin() + static_cast<long>(d.size() / 2), d.end());
      typical = d[d.size() / 2];
    }
  }
  for (std::size_t i = pts.size(); i < all.size(); ++i)
    right_pts[i].x = std::max(0.0f, static_cast<float>(all[i].x - typical));
  std::vector<char> stereo_ok;
  m.klt(lp, rp, all, &right_pts, &stereo_ok);
  Impl::Frame frame;
  frame.X_C0 = X_C0;
  const Eigen::Isometry3d X_0C = X_C0.inverse();
  std::vector<int> next_ids;
  std::vector<cv::Point2f> next_pts;
  for (std::size_t i = 0; i < all.size(); ++i) {
    double ur = std::numeric_limits<double>::quiet_NaN();
    double z = 0;
    if (stereo_ok[i] && std::abs(right_pts[i].y - all[i].y) <= o.max_row_error_px) {
      z = m.depth_of(all[i].x - right_pts[i].x);
      if (z > 0) ur = right_pts[i].x, ++out.stereo_points;
    }
    int id = -1;
    if (i < pts.size()) {
      id = ids[i];
    } else {
      if (z <= 0) continue;  // a new corner needs its depth
      const Eigen::Vector3d p_C((all[i].x - m.g.left.cx_px) * z / m.g.left.fx_px,
                                (all[i].y - m.g.left.cy_px) * z / m.g.left.fx_px, z);
      id = static_cast<int>(m.landmarks.size());
      m.landmarks.push_back(Impl::Landmark{X_0C * p_C, 0});
    }
    ++m.landmarks[static_cast<std::size_t>(id)].seen;
    frame.obs.push_back(Impl::Observation{id, all[i].x, all[i].y, ur});
    next_ids.push_back(id);
    next_pts.push_back(all[i]);
  }

  // 3. The window's adjustment.
  m.window.push_back(frame);
  while (static_cast<int>(m.window.size()) > o.window) m.window.pop_front();
  if (tracked) m.adjust();
  X_C0 = m.window.back().X_C0;
  // Drop what the adjusted pose does not explain.
  {
    std::vector<int> keep_ids;
    std::vector<cv::Point2f> keep_pts;
    std::vector<Impl::Observation> keep_obs;
    for (std::size_t i = 0; i < next_ids.size(); ++i) {
      const Eigen::Vector3d p = X_C0 * m.landmarks[static_cast<std::size_t>(next_ids[i])].p_0;
      if (p.z() < 0.1) continue;
      const double u = m.g.left.fx_px * p.x() / p.z() + m.g.left.cx_px,
                   v = m.g.left.fx_px * p.y() / p.z() + m.g.left.cy_px;
      if (std::hypot(u - next_pts[i].x, v - next_pts[i].y) > 3.0) continue;
      keep_ids.push_back(next_ids[i]);
      keep_pts.push_back(next_pts[i]);
      keep_obs.push_back(m.window.back().obs[i]);
    }
    m.window.back().obs = keep_obs;
    m.track_ids = keep_ids;
    m.track_pts = keep_pts;
  }
  out.covariance = m.covariance(m.window.back());
  if (first || tracked) {
    out.tracked = true;
  } else {
    out.tracked = false;
    if (out.note.empty()) out.note = "lost";
  }
  m.velocity = first ? Eigen::Isometry3d::Identity() : X_C0 * m.X_C0_last.inverse();
  if (!tracked && !first) m.velocity = predicted * m.X_C0_last.inverse();
  m.X_C0_last = X_C0;
  m.prev_pyramid = lp;
  out.X_0C = X_C0.inverse();
  ++m.frames;
  out.ms = now_ms() - t0;
  return out;
}

}  // namespace gridwalk::odometry
