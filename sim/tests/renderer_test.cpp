#include "gridwalk/sim/renderer.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "gridwalk/map/stereo_depth.hpp"
#include "gridwalk/stereo/matcher.hpp"
#include "gridwalk/stereo/range_image.hpp"
#include "gridwalk/stereo/synthetic.hpp"

namespace gridwalk::sim {
namespace {

// One camera model: the simulated head's pair, its calibration rectified by libstereo, and the
// camera libmap's frames take (map::StereoDepth) are the same camera, field for field.
TEST(CameraModelTest, TheHeadTheRectifiedGeometryAndTheMapsCameraAgree) {
  CameraModel head;
  head.width_px = 640;
  head.height_px = 480;
  head.vfov_deg = 44.6;
  head.baseline_m = 0.06;
  const StereoCamera s = head.stereo();
  const stereo::StereoGeometry g = head.calibration().rectified_geometry();
  const PinholeCamera m = map::StereoDepth(head.calibration(), map::StereoDepthOptions()).camera();
  for (const PinholeCamera* c : {&g.left, &m}) {
    EXPECT_EQ(c->fx_px, s.left.fx_px);
    EXPECT_EQ(c->fy_px, s.left.fy_px);
    EXPECT_EQ(c->cx_px, s.left.cx_px);
    EXPECT_EQ(c->cy_px, s.left.cy_px);
    EXPECT_EQ(c->width_px, 640);
    EXPECT_EQ(c->height_px, 480);
  }
  EXPECT_EQ(g.baseline_m, s.baseline_m);
  EXPECT_EQ(g.doffs_px, 0.0);
  EXPECT_NEAR(s.left.vfov_deg(), 44.6, 1e-12);
}

TEST(RendererTest, DepthMatchesTheSceneGeometryPixelByPixel) {
  // A camera 1.2 m up looking along +x at the paper's first board (front face at x = 4): every
  // pixel's depth is where its ray meets the board, the floor, or nothing.
  Scene scene;
  scene.gates.push_back(Gate{});
  const CameraModel cam;
  const Renderer r(scene, cam);
  const Eigen::Isometry3d X_WC = camera_pose(Eigen::Vector3d(0, 0, 1.2), 0.0, 0.0);
  cv::Mat1b image;
  cv::Mat1f depth;
  r.render_view(X_WC, &image, &depth);
  const double f = cam.pinhole().fx_px;
  int board = 0, floor = 0, sky = 0;
  for (int v = 0; v < cam.height_px; v += 3) {
    for (int u = 0; u < cam.width_px; u += 3) {
      // Ray in the world: x forward = camera z, y left = -camera x, z up = -camera y.
      const double dy = -(u - cam.pinhole().cx_px) / f, dz = -(v - cam.pinhole().cy_px) / f;
      const double y4 = 4.0 * dy, z4 = 1.2 + 4.0 * dz;  // where the ray crosses x = 4
      const bool in_board = std::abs(y4) <= 1.0 && z4 >= 0 && z4 <= 2.0;
      const bool in_opening = std::abs(y4) < 0.5 && z4 < 1.2;
      double expected = std::numeric_limits<double>::infinity();
      if (in_board && !in_opening) {
        expected = 4.0;
      } else if (dz < 0) {
        expected = 1.2 / -dz;  // the floor
        // Through the opening or beside the board the floor may still be hit before x = 4, or
        // behind the board's back (then the board's side faces can intervene: skip those).
        if (expected > 4.0 && std::abs(y4) >= 0.49 && std::abs(y4) <= 1.01) continue;
      }
      const float d = depth(v, u);
      if (std::abs(y4) > 0.98 && std::abs(y4) < 1.02) continue;  // the board's outer edge
      if (std::abs(std::abs(y4) - 0.5) < 0.02 || std::abs(z4 - 1.2) < 0.02 ||
          std::abs(z4 - 2.0) < 0.02)
        continue;
      if (std::isinf(expected)) {
        EXPECT_TRUE(std::isinf(d)) << u << "," << v;
        ++sky;
      } else {
        EXPECT_NEAR(d, expected, 1e-4 * expected) << u << "," << v;
        (expected == 4.0 ? board : floor)++;
      }
    }
  }
  EXPECT_GT(board, 1000);
  EXPECT_GT(floor, 1000);
  EXPECT_GT(sky, 100);
}

TEST(RendererTest, CameraPoseFollowsTheConventions) {
  // Looking along +x, turned 90 deg left, tilted down 30 deg: the optical axis meets the floor
  // at h / tan(30 deg) ahead, to the left.
  const Eigen::Isometry3d X = camera_pose(Eigen::Vector3d(1, 2, 1.5), M_PI / 2, M_PI / 6);
  const Eigen::Vector3d z_axis = X.linear().col(2), x_axis = X.linear().col(0),
                        y_axis = X.linear().col(1);
  EXPECT_NEAR(z_axis.x(), 0.0, 1e-12);
  EXPECT_NEAR(z_axis.y(), std::cos(M_PI / 6), 1e-12);
  EXPECT_NEAR(z_axis.z(), -std::sin(M_PI / 6), 1e-12);
  EXPECT_NEAR(x_axis.x(), 1.0, 1e-12);  // camera right = world +x when facing +y
  EXPECT_LT(y_axis.z(), 0.0);           // camera down points down
  Scene floor_only;
  CameraModel cam;
  cam.width_px = 64;
  cam.height_px = 48;
  cv::Mat1b image;
  cv::Mat1f depth;
  Renderer(floor_only, cam).render_view(X, &image, &depth);
  // The centre pixel (between rows 23 and 24): depth along the axis = h / sin(30 deg).
  EXPECT_NEAR(0.5 * (depth(23, 31) + depth(24, 32)), 1.5 / std::sin(M_PI / 6), 0.05);
  EXPECT_TRUE(std::isinf(depth(0, 0)) == false);  // 30 deg down with a 12.7 deg half-fov: all floor
}

TEST(RendererTest, StereoOnTheRenderedPairRecoversTheTrueDepth) {
  const Scene scene = paper_gate_scene();
  const CameraModel cam;
  const Renderer r(scene, cam);
  const RenderedFrame f =
      r.render_stereo(camera_pose(Eigen::Vector3d(0.5, 0.1, 1.25), 0.02, 0.15), 3);
  const stereo::StereoGeometry g = cam.calibration().rectified_geometry();
  stereo::MatcherOptions o;
  o.window = 15;
  const stereo::DisparityRange range = stereo::disparity_range_for_depths(g, 1.0, 10.0);
  o.min_disparity = range.min_disparity;
  o.num_disparities = range.num_disparities;
  stereo::DisparityImage d;
  ASSERT_TRUE(stereo::SadMatcher(o).compute(f.left, f.right, &d));
  const stereo::RangeImage points = stereo::disparity_to_range(d.disparity_px, g);
  std::vector<double> rel;
  long valid = 0, finite_truth = 0;
  for (int v = 0; v < cam.height_px; ++v) {
    for (int u = 0; u < cam.width_px; ++u) {
      const float truth = f.depth_m(v, u);
      if (!std::isfinite(truth)) continue;
      ++finite_truth;
      const float z = points.p_C(v, u)[2];
      if (!std::isfinite(z)) continue;
      ++valid;
      rel.push_back(std::abs(z - truth) / truth);
    }
  }
  ASSERT_GT(valid, 0.7 * finite_truth);
  std::sort(rel.begin(), rel.end());
  EXPECT_LT(rel[rel.size() / 2], 0.005);        // median depth error under 0.5 %
  EXPECT_LT(rel[rel.size() * 95 / 100], 0.03);  // 95 % of points within 3 %
}

TEST(RendererTest, DeterministicForASeedAndNoisyFromFrameToFrame) {
  const Scene scene = paper_gate_scene();
  CameraModel cam;
  cam.width_px = 160;
  cam.height_px = 120;
  const Renderer r(scene, cam);
  const Eigen::Isometry3d X = camera_pose(Eigen::Vector3d(0, 0, 1.2), 0, 0.1);
  const RenderedFrame a = r.render_stereo(X, 1), b = r.render_stereo(X, 1),
                      c = r.render_stereo(X, 2);
  EXPECT_EQ(cv::norm(a.left, b.left, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(a.right, b.right, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(a.left, c.left, cv::NORM_L1), 0.0);
  EXPECT_EQ(cv::norm(a.depth_m, c.depth_m, cv::NORM_INF), 0.0);  // depth carries no noise
  RenderOptions threaded;
  threaded.threads = 3;
  const Renderer rt(scene, cam, threaded);
  const RenderedFrame t = rt.render_stereo(X, 1);
  EXPECT_EQ(cv::norm(a.left, t.left, cv::NORM_INF), 0.0);
}

// A scene's `sky: textured` is a panorama at infinity: textured, and the same in both cameras
// (disparity 0); `sky: plain` is one grey that nothing matches.
TEST(RendererTest, TheScenesSkyIsAPanoramaAtInfinityOrPlain) {
  Scene scene = parse_scene("floor: false\nsky: textured\n", "sky.yaml");
  ASSERT_EQ(scene.sky, Sky::kTextured);
  CameraModel cam;
  cam.width_px = 160;
  cam.height_px = 120;
  RenderOptions quiet;
  quiet.noise_sigma = 0;
  const Eigen::Isometry3d X = camera_pose(Eigen::Vector3d(0, 0, 1.2), 0.3, -0.05);
  const RenderedFrame t = Renderer(scene, cam, quiet).render_stereo(X, 1);
  cv::Scalar mean, sd;
  cv::meanStdDev(t.left, mean, sd);
  EXPECT_GT(sd[0], 8.0);
  EXPECT_EQ(cv::norm(t.left, t.right, cv::NORM_INF), 0.0);  // at infinity: no disparity
  EXPECT_TRUE(std::isinf(t.depth_m(60, 80)));
  scene.sky = Sky::kPlain;
  const RenderedFrame p = Renderer(scene, cam, quiet).render_stereo(X, 1);
  cv::meanStdDev(p.left, mean, sd);
  EXPECT_EQ(sd[0], 0.0);
  EXPECT_EQ(mean[0], 96.0);
  // The options' textured_sky does the same for any scene.
  quiet.textured_sky = true;
  const RenderedFrame o = Renderer(scene, cam, quiet).render_stereo(X, 1);
  EXPECT_EQ(cv::norm(o.left, t.left, cv::NORM_INF), 0.0);
}

}  // namespace
}  // namespace gridwalk::sim
