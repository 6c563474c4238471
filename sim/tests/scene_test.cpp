#include "gridwalk/sim/scene.hpp"

#include <gtest/gtest.h>

#include "gridwalk/core/error.hpp"

namespace gridwalk::sim {
namespace {

std::string error_of(const std::string& yaml) {
  try {
    parse_scene(yaml, "S.yaml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(SceneTest, PaperSceneRoundTripsThroughYaml) {
  const Scene a = paper_gate_scene();
  const Scene b = parse_scene(format_scene(a), "round trip");
  ASSERT_EQ(b.gates.size(), 3u);
  EXPECT_DOUBLE_EQ(b.gates[0].x, 4.0);
  EXPECT_DOUBLE_EQ(b.gates[1].x, 7.0);
  EXPECT_DOUBLE_EQ(b.gates[2].opening_height, 1.6);
  EXPECT_DOUBLE_EQ(b.gates[0].opening_width, 1.0);
  EXPECT_TRUE(b.floor);
}

TEST(SceneTest, GatePartsSurroundTheOpening) {
  Gate g;  // 2 x 2 m board at x = 4, opening 1.0 x 1.2 from the floor
  const std::vector<Box> parts = g.parts();
  ASSERT_EQ(parts.size(), 3u);  // no part below an opening that starts at the floor
  double area = 0;
  for (const Box& b : parts) area += (b.max.y() - b.min.y()) * (b.max.z() - b.min.z());
  EXPECT_NEAR(area, 2.0 * 2.0 - 1.0 * 1.2, 1e-12);
  Scene s;
  s.gates.push_back(g);
  EXPECT_FALSE(s.inside_solid(Eigen::Vector3d(4.02, 0.0, 0.6)));  // in the opening
  EXPECT_TRUE(s.inside_solid(Eigen::Vector3d(4.02, 0.7, 0.6)));   // beside it
  EXPECT_TRUE(s.inside_solid(Eigen::Vector3d(4.02, 0.0, 1.5)));   // above it
  EXPECT_NEAR(s.surface_distance(Eigen::Vector3d(3.9, 0.8, 1.0)), 0.1,
              1e-12);  // in front of the board
  // In the opening: its sides are 0.5 m away, the lintel and the floor 0.6 m.
  EXPECT_NEAR(s.surface_distance(Eigen::Vector3d(4.02, 0.0, 0.6)), 0.5, 1e-12);
  EXPECT_NEAR(s.surface_distance(Eigen::Vector3d(4.02, 0.8, 1.0)), 0.02,
              1e-12);  // inside the board
}

TEST(SceneTest, ErrorsNameTheKey) {
  EXPECT_NE(
      error_of(
          "gates:\n  - {x: 4, thickness: 0.05, board_width: 2, board_height: 2, opening_widht: 1, "
          "opening_height: 1, opening_center_y: 0, opening_bottom: 0}\n")
          .find("gates[0].opening_widht: unknown key"),
      std::string::npos);
  EXPECT_NE(
      error_of(
          "gates:\n  - {x: 4, thickness: -0.05, board_width: 2, board_height: 2, opening_width: 1, "
          "opening_height: 1, opening_center_y: 0, opening_bottom: 0}\n")
          .find("gates[0].thickness = -0.05"),
      std::string::npos);
  EXPECT_NE(
      error_of(
          "gates:\n  - {x: 4, thickness: 0.05, board_width: 2, board_height: 2, opening_width: 1, "
          "opening_height: 1, opening_center_y: 0}\n")
          .find("gates[0].opening_bottom: missing"),
      std::string::npos);
  EXPECT_NE(
      error_of(
          "gates:\n  - {x: 4, thickness: 0.05, board_width: 2, board_height: 2, opening_width: 3, "
          "opening_height: 1, opening_center_y: 0, opening_bottom: 0}\n")
          .find("opening_width = 3"),
      std::string::npos);
  EXPECT_NE(error_of("boxes:\n  - {min: [0, 0, 0], max: [1, 1]}\n").find("boxes[0].max"),
            std::string::npos);
  EXPECT_NE(error_of("boxes:\n  - {min: [0, 0, 0], max: [1, -1, 1]}\n").find("boxes[0].max"),
            std::string::npos);
  EXPECT_NE(error_of("boxes:\n  - {min: [0, 0, x], max: [1, 1, 1]}\n").find("boxes[0].min"),
            std::string::npos);
  EXPECT_NE(error_of("walls: []\n").find("walls: unknown key"), std::string::npos);
  EXPECT_NE(error_of("boxes: [[[\n").find("not YAML"), std::string::npos);
  EXPECT_NE(error_of("").find("empty"), std::string::npos);
  EXPECT_NE(error_of("gates:\n  - {x: .nan, thickness: 0.05, board_width: 2, board_height: 2, "
                     "opening_width: 1, "
                     "opening_height: 1, opening_center_y: 0, opening_bottom: 0}\n")
                .find("gates[0].x"),
            std::string::npos);
  EXPECT_THROW(load_scene("/nonexistent/S.yaml"), InputError);
}

}  // namespace
}  // namespace gridwalk::sim
