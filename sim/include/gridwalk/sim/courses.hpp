#pragma once
/// @file
/// Generated courses for the gate simulation: scenes of obstacle kinds drawn from a distribution
/// (board, board with two openings, beam, corridor, block), in a room or in the open, each with
/// the outcome the robot's own limits make right (pass, or stop before a given obstacle), so
/// that the closed loop is measured as a rate over courses nobody tuned it for.
///
/// The ranges are given for the project's robot (its planner's lowest posture, narrowest width
/// and standing height); for another robot every height h and width w of the distribution maps
/// to h' = h_min' + (h - h_min) H' / H and w' = w_min' + (w - w_min) W' / W, where h_min and w_min
/// are the lowest and narrowest silhouettes of the planner's posture family and H, W the
/// standard posture's height and width (primed: the other robot's). Distances along the path
/// (the obstacles' places, depths, lengths) and the room's width stay as they are.

#include <cstdint>
#include <string>
#include <vector>

#include "gridwalk/sim/scene.hpp"

namespace gridwalk::loco {
class StepPlanner;
}

namespace gridwalk::sim {

struct GateSimOptions;

enum class ObstacleKind {
  kBoard,        //!< a board across the room (2 m high) with one opening
  kTwoOpenings,  //!< a board with two openings, one of them too small
  kBeam,         //!< a beam across the room above the floor
  kCorridor,     //!< walls either side of a corridor, up to the room's walls
  kBlock,        //!< a block from one side wall, room left on the other side
};
const char* obstacle_kind_name(ObstacleKind k);
/// "board", "two_openings", "beam", "corridor" or "block". @throws InputError naming the value.
ObstacleKind parse_obstacle_kind(const std::string& name);
/// Every kind, in the order above.
std::vector<ObstacleKind> all_obstacle_kinds();

/// What a robot passes, from its planner's posture family (as the gate simulation builds it).
struct RobotLimits {
  double lowest_height_m = 0;     //!< the lowest silhouette of the family
  double narrowest_width_m = 0;   //!< the narrowest silhouette of the family
  double standing_height_m = 0;   //!< the standard posture's silhouette
  double standard_width_m = 0;    //!< ... its width
  double clearance_m = 0;         //!< the planner's clearance to the free space's bounds
  double length_m = 0;            //!< the largest extent along the path (front - back)
  double front_m = 0;             //!< the largest extent ahead of the mid-soles point
  double safe_distance_m = 0;     //!< what a stop leaves between the robot and what blocks it
  /// Every posture of the family: its silhouette's height and width and the margin it keeps
  /// each side across (clearance and sway), as the planner keeps them.
  struct Posture {
    double height = 0, width = 0, margin = 0;
  };
  std::vector<Posture> postures;

  /// Whether some posture stands in an opening `width` wide and `height` high with the
  /// planner's clearance and margins and `spare` more on each of width and height.
  bool passes(double width, double height, double spare = 0) const;
  /// The narrowest opening `height` high that some posture stands in (clearance and margins
  /// kept); +inf when none is low enough.
  double narrowest_opening(double height) const;
  /// The limits of a planner's family.
  static RobotLimits of(const loco::StepPlanner& planner);
  /// The limits of the robot the gate simulation's options describe (its URDF, configuration
  /// applied), with the planner the simulation plans with (the head looking ahead).
  /// @throws InputError on a bad robot or options.
  static RobotLimits of(const GateSimOptions& options);
};

/// The distribution courses are drawn from, for the project's robot (see the file's comment for
/// other robots). Ranges are [min, max], uniform.
struct CourseDistribution {
  int min_obstacles = 1, max_obstacles = 3;
  double first_x_m[2] = {3.5, 5.0};  //!< the first obstacle's front face
  double gap_m[2] = {3.0, 4.0};      //!< from one obstacle's back face to the next one's front
  double room_width_m = 3.0;         //!< the room (and the map) across, centred on the path
  /// The back wall stands this far behind the last obstacle's back face: near or far, even odds.
  double wall_near_m[2] = {3.0, 5.0}, wall_far_m[2] = {10.0, 15.0};
  double blocked_share = 0.2;  //!< courses with one impassable obstacle
  /// Courses in the open: no walls, the sky a textured panorama (`sky: textured`), or with
  /// open_sky plain nothing beyond the obstacles to range (a stop that says the map never saw
  /// the space there free is then right: see judge_course).
  double open_share = 0.0;
  Sky open_sky = Sky::kTextured;
  std::vector<ObstacleKind> kinds = all_obstacle_kinds();
  double friction[2] = {0.5, 1.0};
  // Passable obstacles.
  double opening_width_m[2] = {0.75, 1.2}, opening_height_m[2] = {1.25, 1.8};
  double opening_offset_m = 0.45;  //!< the opening's centre up to this far either side
  double board_height_m = 2.0;
  double small_width_m[2] = {0.25, 0.4}, small_height_m[2] = {0.8, 1.0};  //!< the second opening
  double beam_bottom_m[2] = {1.22, 1.45}, beam_depth_m[2] = {0.1, 0.3};
  double beam_thickness_m = 0.25;  //!< the beam's height from its bottom
  double corridor_width_m[2] = {0.8, 1.2}, corridor_length_m[2] = {0.5, 1.5};
  double corridor_offset_m = 0.3, corridor_height_m = 1.8;
  double block_room_m[2] = {1.1, 1.4}, block_depth_m = 0.3, block_height_m[2] = {0.8, 2.0};
  // Impassable obstacles.
  double blocked_width_m[2] = {0.30, 0.42}, blocked_height_m[2] = {0.85, 1.02};
  double blocked_beam_bottom_m[2] = {0.88, 1.03};
  double blocked_corridor_width_m[2] = {0.35, 0.48};
  double blocked_room_m[2] = {0.30, 0.42};
  /// A passable obstacle is drawn again until the robot's own postures pass it with this much
  /// spare in width and height: the ranges' corners (0.75 m wide and 1.25 m high at once) need
  /// a posture both narrow and low that the family does not have (0.9 m wide at 1.25 m), and a
  /// map of 2 cm cells shows an edge to within a cell, so an opening two cells wider than the
  /// robot needs may show no room (0.05 m: two cells and a centimetre).
  double passable_spare_m = 0.05;
  /// The walk's map ends this far past the last obstacle's back face, beyond the room the robot
  /// needs to stand clear of it (its length, front, safe distance).
  double map_margin_m = 0.3;
  /// @throws InputError naming every bad field.
  void validate() const;
};

/// One obstacle of a course, in the world frame (x forward, y left, z up) [m].
struct CourseObstacle {
  ObstacleKind kind = ObstacleKind::kBoard;
  bool passable = true;
  double x_front = 0, x_back = 0;
  /// The opening (board; two_openings: the larger), the corridor, the room beside a block, or
  /// under a beam: its width across (the beam: the room's) and height (the corridor's walls and
  /// the block: their height; the beam: its bottom), its centre across.
  double width = 0, height = 0, center_y = 0;
  /// two_openings: the second, small opening.
  double small_width = 0, small_height = 0, small_center_y = 0;
  /// block: +1 its room is on the left (y > 0), -1 on the right.
  int side = 0;
};

enum class CourseSetting {
  kRoom,  //!< side walls at the room's width and a back wall
  kOpen,  //!< no walls; the sky a textured panorama at infinity
};
const char* course_setting_name(CourseSetting s);

/// One generated course: the scene, its obstacles, the map to use and the outcome expected.
struct Course {
  std::string name;  //!< course_NNN; its scene is NAME.yaml
  Scene scene;
  CourseSetting setting = CourseSetting::kRoom;
  std::vector<CourseObstacle> obstacles;
  double back_wall_x_m = 0;  //!< the back wall's front face (room only)
  double map_end_m = 0, map_width_m = 0;
  double friction = 1.0;
  std::uint32_t noise_seed = 1;
  /// Expected: passed (-1), or stopped before obstacles[blocking] after passing the ones before.
  int blocking = -1;
  bool expect_pass() const { return blocking < 0; }
};

/// Course `index` of the set drawn with `seed`: the same whatever the set's size.
Course generate_course(const CourseDistribution& d, const RobotLimits& robot,
                       const RobotLimits& reference, std::uint64_t seed, int index);
/// `count` courses, course_000 on.
std::vector<Course> generate_courses(const CourseDistribution& d, const RobotLimits& robot,
                                     const RobotLimits& reference, std::uint64_t seed, int count);

/// A course set as written to DIR: its courses and where they came from.
struct CourseSet {
  std::string dir;
  std::uint64_t seed = 0;
  std::string robot, robot_config;  //!< as given to gridwalk courses (empty: the project's)
  RobotLimits limits, reference;
  CourseDistribution distribution;
  std::vector<Course> courses;
};

/// The `gridwalk simulate` arguments of a course of the set, but --out: its scene
/// (DIR/NAME.yaml), map, noise seed and friction, and the set's robot.
std::vector<std::string> simulate_args(const CourseSet& set, const Course& course);

/// Writes every course's scene (DIR/NAME.yaml) and DIR/courses.json (atomically, each file).
/// @throws InputError when DIR cannot be written.
void write_course_set(const CourseSet& set);
/// Reads DIR/courses.json and the scenes it names.
/// @throws InputError naming the file and the field or value that is wrong.
CourseSet read_course_set(const std::string& dir);
/// The same from the text of a courses.json (`source` names it; the scenes are read from
/// `dir`; with `load_scenes` false they are not read).
CourseSet parse_course_set(const std::string& json_text, const std::string& source,
                           const std::string& dir, bool load_scenes = true);

}  // namespace gridwalk::sim
