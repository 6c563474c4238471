#include "gridwalk/core/pose_file.hpp"

#include <gtest/gtest.h>

#include "gridwalk/core/error.hpp"

namespace gridwalk {
namespace {

std::string error_of(const std::string& text) {
  try {
    parse_pose_file(text, "P.txt");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(PoseFileTest, KittiRowsRoundTripAndAreToldFromTum) {
  std::vector<StampedPose> poses(4);
  for (int i = 0; i < 4; ++i) {
    poses[i].stamp = i;
    poses[i].X_WS = Eigen::Translation3d(0.1 * i, -0.02 * i, 1.2 * i) *
                    Eigen::AngleAxisd(0.05 * i, Eigen::Vector3d(0.1, 1, 0.2).normalized());
  }
  const PoseFile k = parse_pose_file(format_kitti_poses(poses), "k");
  EXPECT_EQ(k.format, PoseFileFormat::kKitti);
  ASSERT_EQ(k.poses.size(), 4u);
  for (int i = 0; i < 4; ++i) {
    EXPECT_DOUBLE_EQ(k.poses[i].stamp, i);  // the row index
    EXPECT_LT((k.poses[i].X_WS.matrix() - poses[i].X_WS.matrix()).cwiseAbs().maxCoeff(), 1e-11);
  }
  const PoseFile t = parse_pose_file("# a comment\n" + format_tum(poses), "t");
  EXPECT_EQ(t.format, PoseFileFormat::kTum);
  ASSERT_EQ(t.poses.size(), 4u);
  EXPECT_LT((t.poses[3].X_WS.matrix() - poses[3].X_WS.matrix()).cwiseAbs().maxCoeff(), 1e-14);
  // A KITTI row's rotation as the file gives it: 1.2 m forward along the camera's z.
  const PoseFile one = parse_pose_file(
      "9.999995e-01 7.196824e-04 -6.870876e-04 -1.401751e-02 -7.197717e-04 9.999997e-01 "
      "-1.295633e-04 -2.820321e-02 6.869946e-04 1.300585e-04 9.999998e-01 1.198998e+00\n",
      "06.txt");
  EXPECT_NEAR(one.poses[0].X_WS.translation().z(), 1.198998, 1e-12);
}

TEST(PoseFileTest, BadRowsNameTheLineAndTheField) {
  EXPECT_NE(error_of("1 0 0 0 0 1 0 0 0 0 1\n").find("line 1: 11 fields"), std::string::npos);
  EXPECT_NE(error_of("1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 0 0 1 0 0 0 0 1 x\n").find("line 2: x"),
            std::string::npos);
  EXPECT_NE(error_of("2 0 0 0 0 1 0 0 0 0 1 0\n").find("not orthonormal"), std::string::npos);
  EXPECT_NE(error_of("1 0 0 0 0 1 0 0 0 0 -1 0\n").find("not orthonormal"), std::string::npos);
  EXPECT_NE(error_of("1 0 0 0 0 1 0 0 0 0 1 inf\n").find("not a finite number"), std::string::npos);
  EXPECT_NE(error_of("# nothing\n\n").find("no poses in P.txt"), std::string::npos);
  EXPECT_NE(error_of("1 2 3\n").find("3 fields (expected 8"), std::string::npos);
}

}  // namespace
}  // namespace gridwalk
