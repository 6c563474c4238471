#include "gridwalk/core/tum.hpp"

#include <gtest/gtest.h>

#include "gridwalk/core/error.hpp"

namespace gridwalk {
namespace {

TEST(TumTest, RoundTripKeepsPosesToFullPrecision) {
  std::vector<StampedPose> poses(3);
  for (int i = 0; i < 3; ++i) {
    poses[i].stamp = 0.1 * i;
    poses[i].X_WS = Eigen::Translation3d(1.0 + i, -2.5, 0.3) *
                    Eigen::AngleAxisd(0.3 * i + 0.1, Eigen::Vector3d(1, 2, 3).normalized());
  }
  const std::vector<StampedPose> back = parse_tum(format_tum(poses), "test");
  ASSERT_EQ(back.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_DOUBLE_EQ(back[i].stamp, poses[i].stamp);
    EXPECT_LT((back[i].X_WS.matrix() - poses[i].X_WS.matrix()).norm(), 1e-14);
  }
}

TEST(TumTest, BadLinesNameTheLineAndField) {
  auto error = [](const std::string& text) {
    try {
      parse_tum(text, "P.txt");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error("0 1 2 3 0 0 0 1\n1 1 2 x 0 0 0 1\n").find("P.txt line 2: tz = x"),
            std::string::npos);
  EXPECT_NE(error("0 1 2 nan 0 0 0 1\n").find("tz = nan"), std::string::npos);
  EXPECT_NE(error("0 1 2 3 0 0 0\n").find("7 fields"), std::string::npos);
  EXPECT_NE(error("0 1 2 3 0 0 0 2\n").find("quaternion norm = 2"), std::string::npos);
  EXPECT_NE(error("0 1 2 3 0 0 0 1 9\n").find("more than 8"), std::string::npos);
  EXPECT_EQ(parse_tum("# comment only\n\n0 0 0 0 0 0 0 1 # trailing\n", "x").size(), 1u);
  EXPECT_THROW(read_tum("/nonexistent/poses.txt"), InputError);
}

}  // namespace
}  // namespace gridwalk
