#pragma once
/// @file
/// The world the robot walks in: axis-aligned boxes and gates (boards with an opening) on a floor,
/// in the world frame (x forward, y left, z up, floor at z = 0, metres).

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace gridwalk::sim {

/// An axis-aligned solid box.
struct Box {
  Eigen::Vector3d min = Eigen::Vector3d::Zero();
  Eigen::Vector3d max = Eigen::Vector3d::Zero();
  /// Unsigned distance from p to the box's surface [m] (inside points: to the nearest face).
  double surface_distance(const Eigen::Vector3d& p) const;
  bool contains(const Eigen::Vector3d& p) const;
};

/// A rectangular opening in a board: `width` across (centred on `center_y`), `height` up from
/// `bottom`.
struct Opening {
  double width = 1.0;
  double height = 1.2;
  double center_y = 0.0;
  double bottom = 0.0;
};

/// A board standing in the y-z plane with rectangular openings. Its front face (toward -x) is at
/// `x`; it extends to x + thickness. The board spans board_width across (centred on
/// board_center_y) and board_height up from the floor; the openings lie inside it and do not
/// overlap.
struct Gate {
  double x = 4.0;
  double thickness = 0.05;
  double board_width = 2.0;
  double board_height = 2.0;
  double board_center_y = 0.0;
  std::vector<Opening> openings = {Opening()};
  /// The solid parts: the board less its openings, as boxes (strips across y between the
  /// openings' edges, each cut where openings cross it).
  std::vector<Box> parts() const;
};

/// What the cameras see where a ray hits nothing.
enum class Sky {
  kPlain,     //!< a plain grey that stereo cannot match (a view into the void)
  kTextured,  //!< a textured panorama at infinity (disparity 0): outdoors, or a large hall
};
const char* sky_name(Sky s);
/// The sky named `name` ("plain" or "textured"); none for any other word.
std::optional<Sky> sky_from_name(const std::string& name);

struct Scene {
  std::vector<Box> boxes;
  std::vector<Gate> gates;
  bool floor = true;  //!< a textured floor at z = 0
  std::uint32_t texture_seed = 1;
  Sky sky = Sky::kPlain;

  /// Every solid box: the boxes, then the parts of each gate.
  std::vector<Box> solids() const;
  /// Distance from p to the nearest surface (box faces and the floor) [m].
  double surface_distance(const Eigen::Vector3d& p) const;
  /// True when p is inside a solid or below the floor.
  bool inside_solid(const Eigen::Vector3d& p) const;
};

/// Parses a scene YAML (keys: boxes, gates, floor, texture_seed, sky: plain | textured; see Box
/// and Gate). A gate gives
/// its opening with opening_width, opening_height, opening_center_y, opening_bottom, or several
/// as `openings: [{width, height, center_y, bottom}, ...]`.
/// @throws InputError naming `source` and the key: unknown keys, missing keys, bad values.
Scene parse_scene(const std::string& yaml_text, const std::string& source);
/// Reads a scene file. @throws InputError naming the file.
Scene load_scene(const std::string& path);
/// The scene as YAML that parse_scene reads back.
std::string format_scene(const Scene& scene);

/// The paper's gate scenario (section V): three 2 m x 2 m boards, the first 4 m ahead of the
/// origin and 3 m apart, openings 1.0 x 1.2 m, then 0.8 x 1.6 m and 0.8 x 1.6 m (width x height),
/// centred, from the floor.
Scene paper_gate_scene();

/// The gate simulation's default scene: the paper's gates in a room whose back wall (6 m wide,
/// 3 m high, 0.2 m thick) stands 13 m from the start. Through the openings the cameras see it,
/// as they saw the laboratory behind the boards; without it, rays through the openings end on the
/// floor far beyond the stereo range, and the space behind each opening stays unobserved.
Scene paper_gate_room();

/// The paper's accumulation experiment (Fig. 7): a human-sized figure (1.54 m tall, about 0.6 m
/// across the shoulders) made of boxes, standing at the origin.
Scene paper_figure_scene();

}  // namespace gridwalk::sim
