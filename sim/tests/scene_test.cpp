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
  EXPECT_DOUBLE_EQ(b.gates[2].openings.at(0).height, 1.6);
  EXPECT_DOUBLE_EQ(b.gates[0].openings.at(0).width, 1.0);
  EXPECT_TRUE(b.floor);
}

TEST(SceneTest, TheSkyIsPlainOrTexturedAndRoundTrips) {
  EXPECT_EQ(parse_scene("floor: true\n", "S.yaml").sky, Sky::kPlain);
  const Scene t = parse_scene("sky: textured\n", "S.yaml");
  EXPECT_EQ(t.sky, Sky::kTextured);
  EXPECT_EQ(parse_scene(format_scene(t), "round trip").sky, Sky::kTextured);
  EXPECT_EQ(error_of("sky: blue\n"), "scene S.yaml.sky = blue (expected plain or textured)");
  EXPECT_EQ(error_of("sky: [1]\n"), "scene S.yaml.sky = (not a word) (expected plain or textured)");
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

TEST(SceneTest, GateWithTwoOpeningsLeavesThePostBetweenThem) {
  // A 3 m board with two openings: 0.8 x 1.5 at y = -0.8 and 0.6 x 1.0 at y = +0.7, 0.2 m up.
  const Scene s = parse_scene(
      "gates:\n  - {x: 5, thickness: 0.05, board_width: 3, board_height: 2, openings: "
      "[{width: 0.8, height: 1.5, center_y: -0.8}, {width: 0.6, height: 1.0, center_y: 0.7, "
      "bottom: 0.2}]}\n",
      "two.yaml");
  ASSERT_EQ(s.gates.size(), 1u);
  const Gate& g = s.gates[0];
  ASSERT_EQ(g.openings.size(), 2u);
  EXPECT_DOUBLE_EQ(g.openings[0].bottom, 0.0);  // bottom defaults to the floor
  EXPECT_DOUBLE_EQ(g.openings[1].bottom, 0.2);
  // The parts cover the board less both openings, with no overlap: their areas sum to it, and a
  // grid of points is inside exactly one part or inside an opening.
  double area = 0;
  for (const Box& b : g.parts()) area += (b.max.y() - b.min.y()) * (b.max.z() - b.min.z());
  EXPECT_NEAR(area, 3.0 * 2.0 - 0.8 * 1.5 - 0.6 * 1.0, 1e-12);
  int mismatches = 0;
  for (double y = -1.49; y < 1.5; y += 0.037)
    for (double z = 0.01; z < 2.0; z += 0.031) {
      int in_parts = 0;
      for (const Box& b : g.parts()) in_parts += b.contains(Eigen::Vector3d(5.02, y, z));
      const bool in_opening =
          (std::abs(y + 0.8) < 0.4 && z < 1.5) || (std::abs(y - 0.7) < 0.3 && z > 0.2 && z < 1.2);
      mismatches += in_parts != (in_opening ? 0 : 1);
    }
  EXPECT_EQ(mismatches, 0);
  // The post between them (y from -0.4 to 0.4) is solid from the floor to the top.
  EXPECT_TRUE(s.inside_solid(Eigen::Vector3d(5.02, 0.0, 0.1)));
  EXPECT_TRUE(s.inside_solid(Eigen::Vector3d(5.02, 0.7, 0.1)));    // the sill under opening 2
  EXPECT_FALSE(s.inside_solid(Eigen::Vector3d(5.02, 0.7, 0.5)));   // in opening 2
  EXPECT_FALSE(s.inside_solid(Eigen::Vector3d(5.02, -0.8, 1.4)));  // in opening 1
  // Several openings round-trip as a list; one opening as the old keys.
  const std::string text = format_scene(s);
  EXPECT_NE(text.find("openings: ["), std::string::npos);
  const Scene back = parse_scene(text, "round trip");
  ASSERT_EQ(back.gates.at(0).openings.size(), 2u);
  EXPECT_DOUBLE_EQ(back.gates[0].openings[1].center_y, 0.7);
  EXPECT_DOUBLE_EQ(back.gates[0].openings[1].height, 1.0);
  EXPECT_EQ(format_scene(paper_gate_scene()).find("openings:"), std::string::npos);
}

TEST(SceneTest, OpeningListErrorsNameTheOpening) {
  const std::string head =
      "gates:\n  - {x: 5, thickness: 0.05, board_width: 3, board_height: 2, openings: ";
  EXPECT_NE(error_of(head + "[{width: 0.8, height: 1.5, center_y: -0.8}, {width: 0.8, height: "
                            "1.0, center_y: -0.2}]}\n")
                .find("gates[0].openings[1]: overlaps openings[0]"),
            std::string::npos);
  EXPECT_NE(error_of(head + "[{width: 0.8, height: 2.5, center_y: 0}]}\n")
                .find("gates[0].openings[0].height = 2.5"),
            std::string::npos);
  EXPECT_NE(error_of(head + "[{width: 0.8, height: 1, center_y: 1.3}]}\n")
                .find("gates[0].openings[0].width = 0.8"),
            std::string::npos);
  EXPECT_NE(error_of(head + "[{width: 0.8, heigth: 1, center_y: 0}]}\n")
                .find("gates[0].openings[0].heigth: unknown key"),
            std::string::npos);
  EXPECT_NE(error_of(head + "{width: 0.8}}\n").find("gates[0].openings: expected a list"),
            std::string::npos);
  EXPECT_NE(error_of(head + "[{width: 0.8, height: 1, center_y: 0}], opening_width: 1}\n")
                .find("both openings and opening_*"),
            std::string::npos);
  // Openings side by side, touching, are allowed (a post of zero width).
  EXPECT_EQ(error_of(head + "[{width: 0.8, height: 1, center_y: -0.4}, {width: 0.8, height: 1, "
                            "center_y: 0.4}]}\n"),
            "");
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
