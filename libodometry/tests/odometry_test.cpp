// Stereo odometry on real sequences (KITTI, EuRoC) against their ground truth, on a rendered
// sequence of the project's scene with known poses, and on broken frames.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include <cmath>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "gridwalk/core/error.hpp"
#include "gridwalk/odometry/trajectory.hpp"
#include "gridwalk/sim/renderer.hpp"
#include "gridwalk/sim/scene.hpp"
#include "gridwalk/stereo/image_io.hpp"

namespace gridwalk::odometry {
namespace {

namespace fs = std::filesystem;

std::string shared(const std::string& relative) {
  const fs::path p = fs::path(GRIDWALK_SHARED_DIR) / "datasets" / relative;
  return fs::exists(p) ? p.string() : "";
}

// The dataset's true camera poses in the first camera's frame.
std::vector<Eigen::Isometry3d> truth_of(const stereo::StereoDataset& d) {
  std::vector<Eigen::Isometry3d> out;
  const Eigen::Isometry3d X_0W = d.frames.front().X_WL.inverse();
  for (const stereo::DatasetFrame& f : d.frames) out.push_back(X_0W * f.X_WL);
  return out;
}

std::vector<Eigen::Isometry3d> estimate_of(const DatasetOdometry& r) {
  std::vector<Eigen::Isometry3d> out;
  for (const OdometryFrame& f : r.frames) out.push_back(f.X_0C);
  return out;
}

double median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

TEST(OdometryTest, KittiExcerptAgainstItsGroundTruth) {
  const std::string dir = shared("kitti/odometry_06_0-50/sequences/06");
  if (dir.empty()) GTEST_SKIP() << "the shared KITTI excerpt is absent";
  const stereo::StereoDataset d = stereo::open_dataset(dir);
  cv::setNumThreads(1);  // the per-frame time on one core
  const DatasetOdometry r = run_odometry(d, OdometryOptions());
  cv::setNumThreads(-1);
  ASSERT_EQ(r.frames.size(), d.size());
  const std::vector<Eigen::Isometry3d> gt = truth_of(d);
  const TrajectoryErrors e = trajectory_errors(estimate_of(r), gt, segment_lengths(58.0));
  std::printf(
      "KITTI 06 0-50: %.3f %% translational, %.4f deg/m rotational over %d segments of %s m; ATE "
      "%.3f m, final %.3f m over %.1f m; %d lost; %.1f ms a frame (median); disparity offset "
      "%.3f px\n",
      e.translational_error_pct, e.rotational_error_deg_per_m, e.segments, "10-40", e.ate_rmse_m,
      e.final_position_error_m, e.path_length_m, r.lost, median(r.ms), r.disparity_offset_px);
  // Measured: 0.65 %, 0.0119 deg/m, ATE 0.033 m (the anchor of the issue: 1.12 %, 0.014 deg/m,
  // 0.14 m), 25-35 ms a frame.
  EXPECT_EQ(r.lost, 0);
  EXPECT_LT(e.translational_error_pct, 0.85);
  EXPECT_LT(e.rotational_error_deg_per_m, 0.0135);
  EXPECT_LT(e.ate_rmse_m, 0.07);
  EXPECT_LT(e.final_position_error_m, 0.6);
  // Each pose's covariance: positive definite, a few millimetres to centimetres of position.
  for (std::size_t i = 1; i < r.frames.size(); ++i) {
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eig(r.frames[i].covariance);
    EXPECT_GT(eig.eigenvalues().minCoeff(), 0) << i;
    EXPECT_LT(std::sqrt(r.frames[i].covariance.bottomRightCorner<3, 3>().trace()), 0.1) << i;
  }
}

TEST(OdometryTest, EurocRigStandingStillStaysStill) {
  const std::string dir = shared("euroc/V1_01_easy_frames21-60");
  if (dir.empty()) GTEST_SKIP() << "the shared EuRoC excerpt is absent";
  stereo::DatasetOptions o;
  o.require_poses = false;
  const stereo::StereoDataset d = stereo::open_dataset(dir, o);
  const DatasetOdometry r = run_odometry(d, OdometryOptions());
  ASSERT_EQ(r.frames.size(), 40u);
  double drift = 0, turn = 0;
  for (const OdometryFrame& f : r.frames) {
    drift = std::max(drift, f.X_0C.translation().norm());
    turn = std::max(turn, Eigen::AngleAxisd(f.X_0C.linear()).angle());
  }
  std::printf("EuRoC, standing: drift %.2f mm, turn %.3f deg over 40 frames, %d lost\n",
              1e3 * drift, turn * 180 / M_PI, r.lost);
  EXPECT_EQ(r.lost, 0);
  EXPECT_LT(drift, 0.01);
  EXPECT_LT(turn * 180 / M_PI, 0.2);
}

// A walk past the paper's gates rendered from known poses: 0.1 m a frame with the sway and the
// yaw of a walking robot's head.
struct Rendered {
  std::vector<cv::Mat1b> left, right;
  std::vector<Eigen::Isometry3d> X_0C;
  stereo::StereoGeometry geometry;
};

Rendered render_walk(int frames) {
  const sim::CameraModel camera;
  sim::RenderOptions ro;
  ro.threads = 2;
  const sim::Renderer renderer(sim::paper_gate_room(), camera, ro);
  Rendered r;
  r.geometry = camera.calibration().rectified_geometry();
  Eigen::Isometry3d X_W0 = Eigen::Isometry3d::Identity();
  for (int i = 0; i < frames; ++i) {
    const Eigen::Vector3d p(0.1 * i, 0.03 * std::sin(0.4 * i), 1.3 + 0.01 * std::cos(0.8 * i));
    const Eigen::Isometry3d X_WC = sim::camera_pose(p, 0.05 * std::sin(0.2 * i), 0.08);
    if (i == 0) X_W0 = X_WC;
    const sim::RenderedFrame f = renderer.render_stereo(X_WC, static_cast<std::uint64_t>(i));
    r.left.push_back(f.left);
    r.right.push_back(f.right);
    r.X_0C.push_back(X_W0.inverse() * X_WC);
  }
  return r;
}

TEST(OdometryTest, RenderedWalkWithKnownPoses) {
  const Rendered w = render_walk(36);
  StereoOdometry vo(w.geometry, OdometryOptions());
  std::vector<Eigen::Isometry3d> est;
  int lost = 0;
  for (std::size_t i = 0; i < w.left.size(); ++i) {
    const OdometryFrame f = vo.track(w.left[i], w.right[i]);
    lost += !f.tracked;
    est.push_back(f.X_0C);
  }
  const TrajectoryErrors e = trajectory_errors(est, w.X_0C, {1.0, 2.0, 3.0});
  std::printf(
      "rendered walk: %.3f %% translational, %.4f deg/m rotational (1-3 m segments), final %.1f mm "
      "over %.2f m, %d lost\n",
      e.translational_error_pct, e.rotational_error_deg_per_m, 1e3 * e.final_position_error_m,
      e.path_length_m, lost);
  EXPECT_EQ(lost, 0);
  EXPECT_LT(e.final_position_error_m, 0.01 * e.path_length_m);
  EXPECT_LT(e.translational_error_pct, 1.0);
  EXPECT_LT(e.rotational_error_deg_per_m, 0.1);
}

TEST(OdometryTest, ABlackAndANoiseFrameAreReportedAndTrackingRecovers) {
  Rendered w = render_walk(24);
  w.left[8].setTo(0);  // a black frame
  w.right[8].setTo(0);
  cv::randu(w.left[15], 0, 255);  // a frame of noise
  cv::randu(w.right[15], 0, 255);
  StereoOdometry vo(w.geometry, OdometryOptions());
  std::vector<Eigen::Isometry3d> est;
  std::vector<int> lost_at;
  for (std::size_t i = 0; i < w.left.size(); ++i) {
    const OdometryFrame f = vo.track(w.left[i], w.right[i]);
    if (!f.tracked) {
      lost_at.push_back(static_cast<int>(i));
      EXPECT_FALSE(f.note.empty());
    }
    est.push_back(f.X_0C);
  }
  std::printf("lost at:");
  for (const int i : lost_at) std::printf(" %d", i);
  std::printf("\n");
  // The bad frames are lost (and the one after each, which has no landmarks to follow), the
  // others tracked; the end within 5 cm of the truth after two gaps bridged by the prediction.
  ASSERT_GE(lost_at.size(), 2u);
  EXPECT_LE(lost_at.size(), 4u);
  EXPECT_EQ(lost_at.front(), 8);
  EXPECT_TRUE(std::find(lost_at.begin(), lost_at.end(), 15) != lost_at.end());
  EXPECT_LT((est.back().translation() - w.X_0C.back().translation()).norm(), 0.05);
}

TEST(OdometryTest, BadInputIsNamed) {
  stereo::StereoGeometry g;
  g.left.fx_px = 500;
  g.left.cx_px = 160;
  g.left.cy_px = 120;
  g.baseline_m = 0;
  g.left.width_px = 320;
  g.left.height_px = 240;
  try {
    StereoOdometry vo(g, OdometryOptions());
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("baseline = 0"), std::string::npos) << e.what();
  }
  g.baseline_m = 0.1;
  OdometryOptions bad;
  bad.window = 1;
  bad.klt_window_px = 14;
  try {
    StereoOdometry vo(g, bad);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("window = 1"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("klt-window = 14"), std::string::npos) << e.what();
  }
  // A pair of another size: the frame is lost and says why; a pair with no overlap (the right
  // image of another place) too, and the first frame then has no landmarks.
  StereoOdometry vo(g, OdometryOptions());
  const OdometryFrame f = vo.track(cv::Mat1b(100, 100, std::uint8_t{9}), cv::Mat1b(100, 100));
  EXPECT_FALSE(f.tracked);
  EXPECT_NE(f.note.find("100x100"), std::string::npos) << f.note;
  EXPECT_NE(f.note.find("320x240"), std::string::npos) << f.note;
  const Rendered w = render_walk(2);
  StereoOdometry vo2(w.geometry, OdometryOptions());
  cv::Mat1b elsewhere;
  cv::flip(w.right[0], elsewhere, 1);
  const OdometryFrame a = vo2.track(w.left[0], elsewhere);
  EXPECT_LT(a.stereo_points, 50) << "no overlap: few stereo matches";
  const OdometryFrame b = vo2.track(w.left[1], w.right[1]);
  EXPECT_FALSE(b.tracked) << "nothing to follow from a frame without stereo";
  EXPECT_NE(b.note.find("landmarks"), std::string::npos) << b.note;
}

}  // namespace
}  // namespace gridwalk::odometry
