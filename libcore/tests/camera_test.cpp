// The one camera model: a pinhole camera from its field of view, and a stereo pair's depth and
// disparity, each checked against the formula written out here.
#include "gridwalk/core/camera.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace gridwalk {
namespace {

TEST(CameraTest, FromTheFieldOfViewAndBack) {
  // The paper's head: 616 x 472 px, 25.4 deg high.
  const PinholeCamera c = PinholeCamera::from_vfov(616, 472, 25.4);
  EXPECT_DOUBLE_EQ(c.fx_px, 236.0 / std::tan(12.7 * M_PI / 180));
  EXPECT_EQ(c.fx_px, c.fy_px);
  EXPECT_EQ(c.cx_px, 307.5);
  EXPECT_EQ(c.cy_px, 235.5);
  EXPECT_EQ(c.width_px, 616);
  EXPECT_EQ(c.height_px, 472);
  EXPECT_NEAR(c.vfov_deg(), 25.4, 1e-12);
  // JVRC-1's: 640 x 480 px, 1 rad across.
  PinholeCamera j =
      PinholeCamera::from_vfov(640, 480, 2 * std::atan(0.75 * std::tan(0.5)) * 180 / M_PI);
  EXPECT_NEAR(j.fx_px, 320 / std::tan(0.5), 1e-9);
  EXPECT_NEAR(j.hfov_deg(), 180 / M_PI, 1e-9);
}

TEST(CameraTest, DepthAndDisparityAreInverse) {
  StereoCamera s;
  s.left = PinholeCamera::from_vfov(640, 480, 45);
  s.baseline_m = 0.12;
  s.doffs_px = 3;
  for (const double z : {0.5, 1.7, 4.0, 40.0}) {
    const double d = s.disparity_of(z);
    EXPECT_NEAR(d, s.left.fx_px * 0.12 / z - 3, 1e-12);
    EXPECT_NEAR(s.depth_of(d), z, 1e-12 * z);
  }
  EXPECT_TRUE(std::isinf(s.depth_of(-3)));  // d + doffs <= 0: at infinity
}

}  // namespace
}  // namespace gridwalk
