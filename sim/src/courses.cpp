#include "gridwalk/sim/courses.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>

#include "gridwalk/core/atomic_file.hpp"
#include "gridwalk/core/error.hpp"
#include "gridwalk/loco/robot_model.hpp"
#include "gridwalk/loco/step_planner.hpp"
#include "gridwalk/sim/gate_simulation.hpp"

namespace gridwalk::sim {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr const char* kFormat = "gridwalk courses 1";
constexpr double kInf = std::numeric_limits<double>::infinity();

// A portable stream of uniform numbers (splitmix64): the same courses on every standard library.
class Draw {
 public:
  explicit Draw(std::uint64_t seed) : s_(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (s_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double unit() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  double uniform(double a, double b) { return a + (b - a) * unit(); }
  double uniform(const double (&r)[2]) { return uniform(r[0], r[1]); }
  int integer(int lo, int hi) {  // [lo, hi]
    return lo + static_cast<int>(next() % static_cast<std::uint64_t>(hi - lo + 1));
  }
  bool chance(double p) { return unit() < p; }

 private:
  std::uint64_t s_;
};

double round_to(double v, double unit) { return std::round(v / unit) * unit; }

// The distribution's heights and widths for the robot (see the file comment of courses.hpp).
struct Scale {
  const RobotLimits& robot;
  const RobotLimits& ref;
  double height(double h) const {
    return robot.lowest_height_m +
           (h - ref.lowest_height_m) * robot.standing_height_m / ref.standing_height_m;
  }
  double width(double w) const {
    return robot.narrowest_width_m +
           (w - ref.narrowest_width_m) * robot.standard_width_m / ref.standard_width_m;
  }
  // Drawn, to the millimetre.
  double height(Draw& d, const double (&r)[2]) const { return round_to(height(d.uniform(r)), 1e-3); }
  double width(Draw& d, const double (&r)[2]) const { return round_to(width(d.uniform(r)), 1e-3); }
};

Box box(double x0, double x1, double y0, double y1, double z0, double z1) {
  return {Eigen::Vector3d(x0, y0, z0), Eigen::Vector3d(x1, y1, z1)};
}

// Draws until `ok` holds (a passable obstacle the robot passes with the spare, an impassable one
// it does not pass at all).
template <class F, class Ok>
void draw_until(const char* what, F draw, Ok ok) {
  for (int k = 0; k < 200; ++k) {
    draw();
    if (ok()) return;
  }
  throw InputError(std::string("courses: the distribution's ranges for ") + what +
                   " hold nothing the robot's limits make what they should be (passable with the "
                   "spare, or impassable); check the robot's postures");
}

// One obstacle with its front at x; its solids go into the scene.
CourseObstacle make_obstacle(ObstacleKind kind, bool passable, double x, const CourseDistribution& d,
                             const Scale& s, Draw& rng, Scene* scene) {
  const RobotLimits& robot = s.robot;
  const double half_room = 0.5 * d.room_width_m;
  const double spare = d.passable_spare_m;
  CourseObstacle o;
  o.kind = kind;
  o.passable = passable;
  o.x_front = x;
  // An opening (board, two_openings): passable, or too narrow or too low.
  auto opening = [&] {
    if (passable) {
      draw_until(
          "an opening",
          [&] {
            o.width = s.width(rng, d.opening_width_m);
            o.height = s.height(rng, d.opening_height_m);
          },
          [&] { return robot.passes(o.width, o.height, spare); });
    } else {
      const bool narrow = rng.chance(0.5);
      draw_until(
          "an impassable opening",
          [&] {
            o.width = narrow ? s.width(rng, d.blocked_width_m) : s.width(rng, d.opening_width_m);
            o.height =
                narrow ? s.height(rng, d.opening_height_m) : s.height(rng, d.blocked_height_m);
          },
          [&] { return !robot.passes(o.width, o.height); });
    }
    o.width = std::min(o.width, d.room_width_m - 0.2);
    const double off = std::min(d.opening_offset_m, half_room - 0.05 - 0.5 * o.width);
    o.center_y = round_to(rng.uniform(-off, off), 1e-3);
  };
  switch (kind) {
    case ObstacleKind::kBoard:
    case ObstacleKind::kTwoOpenings: {
      opening();
      Gate g;
      g.x = x;
      g.thickness = 0.05;
      g.board_width = d.room_width_m;
      g.board_height = round_to(std::max(s.height(d.board_height_m), o.height + 0.1), 1e-3);
      g.board_center_y = 0;
      g.openings = {Opening{o.width, o.height, o.center_y, 0.0}};
      if (kind == ObstacleKind::kTwoOpenings) {
        draw_until(
            "the small opening",
            [&] {
              o.small_width = s.width(rng, d.small_width_m);
              o.small_height = s.height(rng, d.small_height_m);
            },
            [&] { return !robot.passes(o.small_width, o.small_height); });
        // Beside the other, on the side with more board, 0.15 - 0.5 m of board between them.
        const double side = o.center_y >= 0 ? -1.0 : 1.0;
        const double inner = o.center_y + side * 0.5 * o.width;  // the other's edge toward it
        const double room = half_room - 0.05 - side * inner;     // board left on that side
        const double gap = std::min(rng.uniform(0.15, 0.5), room - o.small_width);
        o.small_center_y = round_to(inner + side * (gap + 0.5 * o.small_width), 1e-3);
        g.openings.push_back(Opening{o.small_width, o.small_height, o.small_center_y, 0.0});
      }
      scene->gates.push_back(g);
      o.x_back = round_to(x + g.thickness, 1e-3);
      break;
    }
    case ObstacleKind::kBeam: {
      if (passable) {
        draw_until(
            "a beam", [&] { o.height = s.height(rng, d.beam_bottom_m); },
            [&] { return robot.passes(d.room_width_m, o.height, spare); });
      } else {
        draw_until(
            "an impassable beam", [&] { o.height = s.height(rng, d.blocked_beam_bottom_m); },
            [&] { return !robot.passes(d.room_width_m, o.height); });
      }
      o.width = d.room_width_m;
      o.x_back = round_to(x + rng.uniform(d.beam_depth_m), 0.01);
      scene->boxes.push_back(
          box(x, o.x_back, -half_room, half_room, o.height, o.height + d.beam_thickness_m));
      break;
    }
    case ObstacleKind::kCorridor: {
      if (passable) {
        draw_until(
            "a corridor", [&] { o.width = s.width(rng, d.corridor_width_m); },
            [&] { return robot.passes(o.width, kInf, spare); });
      } else {
        draw_until(
            "an impassable corridor", [&] { o.width = s.width(rng, d.blocked_corridor_width_m); },
            [&] { return !robot.passes(o.width, kInf); });
      }
      o.width = std::min(o.width, d.room_width_m - 0.2);
      const double off = std::min(d.corridor_offset_m, half_room - 0.1 - 0.5 * o.width);
      o.center_y = round_to(rng.uniform(-off, off), 1e-3);
      o.height = round_to(s.height(d.corridor_height_m), 1e-3);
      o.x_back = round_to(x + rng.uniform(d.corridor_length_m), 0.01);
      scene->boxes.push_back(
          box(x, o.x_back, o.center_y + 0.5 * o.width, half_room, 0.0, o.height));
      scene->boxes.push_back(
          box(x, o.x_back, -half_room, o.center_y - 0.5 * o.width, 0.0, o.height));
      break;
    }
    case ObstacleKind::kBlock: {
      if (passable) {
        draw_until(
            "a block's room", [&] { o.width = s.width(rng, d.block_room_m); },
            [&] { return robot.passes(o.width, kInf, spare); });
      } else {
        draw_until(
            "an impassable block's room", [&] { o.width = s.width(rng, d.blocked_room_m); },
            [&] { return !robot.passes(o.width, kInf); });
      }
      o.width = std::min(o.width, d.room_width_m - 0.2);
      o.side = rng.chance(0.5) ? 1 : -1;
      o.center_y = o.side * (half_room - 0.5 * o.width);  // the room's middle
      o.height = s.height(rng, d.block_height_m);
      o.x_back = round_to(x + d.block_depth_m, 1e-3);
      if (o.side > 0) {
        scene->boxes.push_back(box(x, o.x_back, -half_room, half_room - o.width, 0.0, o.height));
      } else {
        scene->boxes.push_back(box(x, o.x_back, -half_room + o.width, half_room, 0.0, o.height));
      }
      break;
    }
  }
  return o;
}

// --- JSON ---------------------------------------------------------------------------------------

json limits_json(const RobotLimits& l) {
  // What it passes: the narrowest opening at each height, every 5 cm.
  json openings = json::array();
  for (double h = std::ceil((l.lowest_height_m + l.clearance_m) / 0.05) * 0.05;
       h <= l.standing_height_m + l.clearance_m + 0.05; h += 0.05)
    openings.push_back({round_to(h, 0.01), round_to(l.narrowest_opening(h), 0.001)});
  return {{"narrowest_opening_by_height_m", openings},{"lowest_height_m", l.lowest_height_m},     {"narrowest_width_m", l.narrowest_width_m},
          {"standing_height_m", l.standing_height_m}, {"standard_width_m", l.standard_width_m},
          {"clearance_m", l.clearance_m},             {"length_m", l.length_m},
          {"front_m", l.front_m},                     {"safe_distance_m", l.safe_distance_m}};
}

json obstacle_json(const CourseObstacle& o) {
  json j = {{"kind", obstacle_kind_name(o.kind)},
            {"passable", o.passable},
            {"x_front_m", o.x_front},
            {"x_back_m", o.x_back}};
  switch (o.kind) {
    case ObstacleKind::kBoard:
      j.update({{"width_m", o.width}, {"height_m", o.height}, {"center_y_m", o.center_y}});
      break;
    case ObstacleKind::kTwoOpenings:
      j.update({{"width_m", o.width},
                {"height_m", o.height},
                {"center_y_m", o.center_y},
                {"small_width_m", o.small_width},
                {"small_height_m", o.small_height},
                {"small_center_y_m", o.small_center_y}});
      break;
    case ObstacleKind::kBeam:
      j.update({{"bottom_m", o.height}, {"depth_m", o.x_back - o.x_front}, {"width_m", o.width}});
      break;
    case ObstacleKind::kCorridor:
      j.update({{"width_m", o.width},
                {"center_y_m", o.center_y},
                {"length_m", o.x_back - o.x_front},
                {"height_m", o.height}});
      break;
    case ObstacleKind::kBlock:
      j.update({{"room_m", o.width},
                {"side", o.side > 0 ? "left" : "right"},
                {"height_m", o.height},
                {"center_y_m", o.center_y}});
      break;
  }
  return j;
}

// Strict reading of the JSON: a missing or mistyped field is named with its path.
class Reader {
 public:
  Reader(const json& j, std::string where) : j_(j), where_(std::move(where)) {
    if (!j_.is_object()) throw InputError(where_ + " (expected an object)");
  }
  bool has(const char* key) const { return j_.contains(key); }
  const json& at(const char* key) const {
    if (!j_.contains(key)) throw InputError(where_ + "." + key + ": missing");
    return j_.at(key);
  }
  double number(const char* key) const {
    const json& v = at(key);
    if (!v.is_number() || !std::isfinite(v.get<double>()))
      throw InputError(where_ + "." + key + " = " + v.dump() + " (expected a finite number)");
    return v.get<double>();
  }
  std::int64_t integer(const char* key, std::int64_t lo, std::int64_t hi) const {
    const json& v = at(key);
    if (!v.is_number_integer() || v.get<std::int64_t>() < lo || v.get<std::int64_t>() > hi)
      throw InputError(where_ + "." + key + " = " + v.dump() + " (expected an integer " +
                       std::to_string(lo) + " to " + std::to_string(hi) + ")");
    return v.get<std::int64_t>();
  }
  std::string text(const char* key) const {
    const json& v = at(key);
    if (!v.is_string()) throw InputError(where_ + "." + key + " = " + v.dump() + " (expected text)");
    return v.get<std::string>();
  }
  bool flag(const char* key) const {
    const json& v = at(key);
    if (!v.is_boolean())
      throw InputError(where_ + "." + key + " = " + v.dump() + " (expected true or false)");
    return v.get<bool>();
  }
  std::string where(const char* key) const { return where_ + "." + key; }
  const std::string& where() const { return where_; }

 private:
  const json& j_;
  std::string where_;
};

bool safe_name(const std::string& s) {
  if (s.empty() || s.size() > 100 || s == "." || s == "..") return false;
  return std::all_of(s.begin(), s.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.';
  });
}

CourseObstacle read_obstacle(const Reader& r) {
  CourseObstacle o;
  o.kind = parse_obstacle_kind(r.text("kind"));
  o.passable = r.flag("passable");
  o.x_front = r.number("x_front_m");
  o.x_back = r.number("x_back_m");
  if (!(o.x_back >= o.x_front))
    throw InputError(r.where("x_back_m") + " = " + format_number(o.x_back) +
                     " (expected >= x_front_m " + format_number(o.x_front) + ")");
  switch (o.kind) {
    case ObstacleKind::kBoard:
      o.width = r.number("width_m");
      o.height = r.number("height_m");
      o.center_y = r.number("center_y_m");
      break;
    case ObstacleKind::kTwoOpenings:
      o.width = r.number("width_m");
      o.height = r.number("height_m");
      o.center_y = r.number("center_y_m");
      o.small_width = r.number("small_width_m");
      o.small_height = r.number("small_height_m");
      o.small_center_y = r.number("small_center_y_m");
      break;
    case ObstacleKind::kBeam:
      o.height = r.number("bottom_m");
      o.width = r.number("width_m");
      break;
    case ObstacleKind::kCorridor:
      o.width = r.number("width_m");
      o.center_y = r.number("center_y_m");
      o.height = r.number("height_m");
      break;
    case ObstacleKind::kBlock: {
      o.width = r.number("room_m");
      o.height = r.number("height_m");
      o.center_y = r.number("center_y_m");
      const std::string side = r.text("side");
      if (side != "left" && side != "right")
        throw InputError(r.where("side") + " = " + side + " (expected left or right)");
      o.side = side == "left" ? 1 : -1;
      break;
    }
  }
  return o;
}

}  // namespace

const char* obstacle_kind_name(ObstacleKind k) {
  switch (k) {
    case ObstacleKind::kBoard:
      return "board";
    case ObstacleKind::kTwoOpenings:
      return "two_openings";
    case ObstacleKind::kBeam:
      return "beam";
    case ObstacleKind::kCorridor:
      return "corridor";
    case ObstacleKind::kBlock:
      return "block";
  }
  return "?";
}

std::vector<ObstacleKind> all_obstacle_kinds() {
  return {ObstacleKind::kBoard, ObstacleKind::kTwoOpenings, ObstacleKind::kBeam,
          ObstacleKind::kCorridor, ObstacleKind::kBlock};
}

ObstacleKind parse_obstacle_kind(const std::string& name) {
  for (ObstacleKind k : all_obstacle_kinds())
    if (name == obstacle_kind_name(k)) return k;
  throw InputError("obstacle kind = " + name +
                   " (expected board, two_openings, beam, corridor or block)");
}

const char* course_setting_name(CourseSetting s) {
  return s == CourseSetting::kOpen ? "open" : "room";
}

bool RobotLimits::passes(double width, double height, double spare) const {
  for (const Posture& p : postures)
    if (p.height + clearance_m + spare <= height && p.width + 2 * p.margin + spare <= width)
      return true;
  return false;
}

double RobotLimits::narrowest_opening(double height) const {
  double w = kInf;
  for (const Posture& p : postures)
    if (p.height + clearance_m <= height) w = std::min(w, p.width + 2 * p.margin);
  return w;
}

RobotLimits RobotLimits::of(const loco::StepPlanner& planner) {
  RobotLimits l;
  const int L = planner.levels();
  l.lowest_height_m = l.narrowest_width_m = kInf;
  for (int d = 0; d <= L; ++d) {
    for (int n = 0; n <= L; ++n) {
      const loco::PostureLevel& p = planner.level(d, n);
      l.postures.push_back({p.height, p.width, planner.lateral_margin(p)});
      l.lowest_height_m = std::min(l.lowest_height_m, p.height);
      l.narrowest_width_m = std::min(l.narrowest_width_m, p.width);
    }
  }
  l.standing_height_m = planner.level(0, 0).height;
  l.standard_width_m = planner.level(0, 0).width;
  l.clearance_m = planner.options().clearance_m;
  l.front_m = planner.front();
  l.length_m = planner.front() - planner.back();
  l.safe_distance_m = planner.options().safe_distance_m;
  return l;
}

RobotLimits RobotLimits::of(const GateSimOptions& o) {
  const loco::RobotModel model = loco::RobotModel::load(
      o.robot_urdf.empty() ? loco::default_robot_path() : o.robot_urdf);
  loco::PatternOptions ahead = o.pattern;
  ahead.view_gaze_max_rad = 0;  // the planner of the head looking ahead, as the simulation's
  const loco::PatternGenerator generator(model, ahead);
  const loco::StepPlanner planner(generator, o.planner);
  RobotLimits l = of(planner);
  if (o.gaze.max_rad > 0) {  // the turned head's family reaches further ahead
    loco::PatternOptions turned = o.pattern;
    turned.view_gaze_max_rad = o.gaze.max_rad;
    const loco::PatternGenerator g2(model, turned);
    const loco::StepPlanner p2(g2, o.planner);
    l.front_m = std::max(l.front_m, p2.front());
    l.length_m = std::max(l.length_m, p2.front() - p2.back());
  }
  return l;
}

void CourseDistribution::validate() const {
  FieldErrors e;
  auto range = [&](const char* name, const double (&r)[2], double lo, double hi) {
    if (!(r[0] >= lo && r[1] >= r[0] && r[1] <= hi))
      e.add(name, format_number(r[0]) + " to " + format_number(r[1]),
            "a range within " + format_number(lo) + " to " + format_number(hi));
  };
  if (min_obstacles < 1 || max_obstacles < min_obstacles || max_obstacles > 10)
    e.add("obstacles", std::to_string(min_obstacles) + " to " + std::to_string(max_obstacles),
          "1 to 10");
  range("first_x", first_x_m, 3.5, 50);
  range("gap", gap_m, 0.5, 50);
  range("wall_near", wall_near_m, 0.5, 100);
  range("wall_far", wall_far_m, 0.5, 100);
  range("friction", friction, 0.01, 10);
  if (!(room_width_m >= 1 && room_width_m <= 20))
    e.add("room_width", format_number(room_width_m), "1 to 20 m");
  if (!(blocked_share >= 0 && blocked_share <= 1))
    e.add("blocked-share", format_number(blocked_share), "0 to 1");
  if (!(open_share >= 0 && open_share <= 1))
    e.add("open-share", format_number(open_share), "0 to 1");
  if (kinds.empty()) e.add("kinds", "(none)", "at least one obstacle kind");
  e.throw_if_any("bad course distribution");
}

Course generate_course(const CourseDistribution& d, const RobotLimits& robot,
                       const RobotLimits& reference, std::uint64_t seed, int index) {
  d.validate();
  Draw rng(seed * 0x9E3779B97F4A7C15ull + static_cast<std::uint64_t>(index) * 0xD1B54A32D192ED03ull +
           1);
  const Scale scale{robot, reference};
  Course c;
  char name[32];
  std::snprintf(name, sizeof name, "course_%03d", index);
  c.name = name;
  c.scene.texture_seed = static_cast<std::uint32_t>(rng.next() & 0xFFFFFFFFu);
  c.noise_seed = static_cast<std::uint32_t>(rng.integer(1, 1000000));
  c.friction = round_to(rng.uniform(d.friction), 0.01);
  c.setting = rng.chance(d.open_share) ? CourseSetting::kOpen : CourseSetting::kRoom;
  const int n = rng.integer(d.min_obstacles, d.max_obstacles);
  if (rng.chance(d.blocked_share)) c.blocking = rng.integer(0, n - 1);
  double x = round_to(rng.uniform(d.first_x_m), 0.01);
  for (int i = 0; i < n; ++i) {
    const ObstacleKind kind =
        d.kinds[static_cast<std::size_t>(rng.integer(0, static_cast<int>(d.kinds.size()) - 1))];
    c.obstacles.push_back(make_obstacle(kind, i != c.blocking, x, d, scale, rng, &c.scene));
    x = round_to(c.obstacles.back().x_back + rng.uniform(d.gap_m), 0.01);
  }
  const double last_back = c.obstacles.back().x_back;
  c.map_width_m = d.room_width_m;
  c.map_end_m = round_to(last_back + robot.length_m + robot.safe_distance_m + 0.05 +
                             d.map_margin_m + 0.005,
                         0.01);
  const double half = 0.5 * d.room_width_m;
  if (c.setting == CourseSetting::kRoom) {
    const bool near = rng.chance(0.5);
    c.back_wall_x_m =
        round_to(last_back + rng.uniform(near ? d.wall_near_m : d.wall_far_m), 0.01);
    c.back_wall_x_m = std::max(c.back_wall_x_m, c.map_end_m + 0.1);
    const double top = std::max(2.5, scale.height(d.board_height_m) + 0.5);
    c.scene.boxes.push_back(box(-1.0, c.back_wall_x_m, half, half + 0.1, 0.0, top));
    c.scene.boxes.push_back(box(-1.0, c.back_wall_x_m, -half - 0.1, -half, 0.0, top));
    c.scene.boxes.push_back(
        box(c.back_wall_x_m, c.back_wall_x_m + 0.2, -half - 0.1, half + 0.1, 0.0, top + 0.5));
    c.scene.sky = Sky::kPlain;
  } else {
    c.scene.sky = d.open_sky;
  }
  return c;
}

std::vector<Course> generate_courses(const CourseDistribution& d, const RobotLimits& robot,
                                     const RobotLimits& reference, std::uint64_t seed, int count) {
  if (count < 1 || count > 100000)
    throw InputError("--count = " + std::to_string(count) + " (1 to 100000)");
  std::vector<Course> out;
  out.reserve(static_cast<std::size_t>(count));
  for (int i = 0; i < count; ++i) out.push_back(generate_course(d, robot, reference, seed, i));
  return out;
}

std::vector<std::string> simulate_args(const CourseSet& set, const Course& c) {
  std::vector<std::string> a = {"--scene",     (fs::path(set.dir) / (c.name + ".yaml")).string(),
                                "--map-width", format_number(c.map_width_m),
                                "--map-end",   format_number(c.map_end_m),
                                "--seed",      std::to_string(c.noise_seed),
                                "--friction",  format_number(c.friction)};
  if (!set.robot.empty()) a.insert(a.end(), {"--robot", set.robot});
  if (!set.robot_config.empty()) a.insert(a.end(), {"--robot-config", set.robot_config});
  return a;
}

void write_course_set(const CourseSet& set) {
  std::error_code ec;
  fs::create_directories(set.dir, ec);
  if (!fs::is_directory(set.dir, ec))
    throw InputError("--out = " + set.dir + " (cannot create the folder)");
  json courses = json::array();
  for (const Course& c : set.courses) {
    write_bytes_atomically((fs::path(set.dir) / (c.name + ".yaml")).string(),
                           format_scene(c.scene));
    json obstacles = json::array();
    std::vector<std::string> kinds;
    for (const CourseObstacle& o : c.obstacles) {
      obstacles.push_back(obstacle_json(o));
      kinds.push_back(obstacle_kind_name(o.kind));
    }
    json j = {{"name", c.name},
              {"scene", c.name + ".yaml"},
              {"setting", course_setting_name(c.setting)},
              {"sky", sky_name(c.scene.sky)},
              {"kinds", kinds},
              {"obstacles", obstacles},
              {"map_end_m", c.map_end_m},
              {"map_width_m", c.map_width_m},
              {"friction", c.friction},
              {"noise_seed", c.noise_seed},
              {"texture_seed", c.scene.texture_seed},
              {"expected", c.expect_pass() ? "pass" : "stop"},
              {"blocking", c.blocking}};
    if (c.setting == CourseSetting::kRoom) j["back_wall_x_m"] = c.back_wall_x_m;
    if (!c.expect_pass()) {
      j["stop_before_x_m"] = c.obstacles[static_cast<std::size_t>(c.blocking)].x_front;
      j["passed_before"] = c.blocking;
    }
    courses.push_back(j);
  }
  const CourseDistribution& d = set.distribution;
  std::vector<std::string> kinds;
  for (ObstacleKind k : d.kinds) kinds.push_back(obstacle_kind_name(k));
  const json top = {
      {"format", kFormat},
      {"seed", set.seed},
      {"count", set.courses.size()},
      {"robot", set.robot},
      {"robot_config", set.robot_config},
      {"robot_limits", limits_json(set.limits)},
      {"reference_limits", limits_json(set.reference)},
      {"distribution",
       {{"kinds", kinds},
        {"blocked_share", d.blocked_share},
        {"open_share", d.open_share},
        {"open_sky", sky_name(d.open_sky)},
        {"obstacles", {d.min_obstacles, d.max_obstacles}},
        {"room_width_m", d.room_width_m},
        {"passable_spare_m", d.passable_spare_m},
        {"scaling",
         "for this robot a height h of the distribution is h_min + (h - h_min_ref) H / H_ref, "
         "a width w_min + (w - w_min_ref) W / W_ref (robot_limits: lowest_height_m, "
         "narrowest_width_m, standing_height_m, standard_width_m; reference_limits: the "
         "project's robot's)"}}},
      {"courses", courses}};
  write_bytes_atomically((fs::path(set.dir) / "courses.json").string(), top.dump(1) + "\n");
}

CourseSet parse_course_set(const std::string& text, const std::string& source,
                           const std::string& dir, bool load_scenes) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    throw InputError(source + ": not JSON (" + e.what() + ")");
  }
  const Reader top(j, source);
  if (top.text("format") != kFormat)
    throw InputError(source + ".format = " + top.text("format") + " (expected " + kFormat + ")");
  CourseSet set;
  set.dir = dir;
  set.seed = static_cast<std::uint64_t>(top.integer("seed", 0, std::numeric_limits<std::int64_t>::max()));
  set.robot = top.text("robot");
  set.robot_config = top.text("robot_config");
  const json& list = top.at("courses");
  if (!list.is_array() || list.empty())
    throw InputError(source + ".courses (expected a list of at least one course)");
  for (std::size_t i = 0; i < list.size(); ++i) {
    const Reader r(list[i], source + ".courses[" + std::to_string(i) + "]");
    Course c;
    c.name = r.text("name");
    if (!safe_name(c.name))
      throw InputError(r.where("name") + " = " + c.name +
                       " (expected letters, digits, '_', '-' or '.': it names a folder)");
    for (const Course& other : set.courses)
      if (other.name == c.name) throw InputError(r.where("name") + " = " + c.name + " (twice)");
    const std::string setting = r.text("setting");
    if (setting != "room" && setting != "open")
      throw InputError(r.where("setting") + " = " + setting + " (expected room or open)");
    c.setting = setting == "open" ? CourseSetting::kOpen : CourseSetting::kRoom;
    // The sky beyond (sets written before it was recorded: textured in the open, plain in a
    // room); the scene file, where read, says the same.
    c.scene.sky = c.setting == CourseSetting::kOpen ? Sky::kTextured : Sky::kPlain;
    if (r.has("sky")) {
      const std::string sky = r.text("sky");
      const std::optional<Sky> s = sky_from_name(sky);
      if (!s) throw InputError(r.where("sky") + " = " + sky + " (expected plain or textured)");
      c.scene.sky = *s;
    }
    c.map_end_m = r.number("map_end_m");
    c.map_width_m = r.number("map_width_m");
    c.friction = r.number("friction");
    c.noise_seed = static_cast<std::uint32_t>(r.integer("noise_seed", 0, 0xFFFFFFFFll));
    if (c.setting == CourseSetting::kRoom) c.back_wall_x_m = r.number("back_wall_x_m");
    const json& obstacles = r.at("obstacles");
    if (!obstacles.is_array() || obstacles.empty())
      throw InputError(r.where("obstacles") + " (expected a list of at least one obstacle)");
    for (std::size_t k = 0; k < obstacles.size(); ++k)
      c.obstacles.push_back(
          read_obstacle(Reader(obstacles[k], r.where("obstacles") + "[" + std::to_string(k) + "]")));
    const std::string expected = r.text("expected");
    if (expected != "pass" && expected != "stop")
      throw InputError(r.where("expected") + " = " + expected + " (expected pass or stop)");
    c.blocking = static_cast<int>(
        r.integer("blocking", -1, static_cast<std::int64_t>(c.obstacles.size()) - 1));
    if ((expected == "pass") != (c.blocking < 0))
      throw InputError(r.where("blocking") + " = " + std::to_string(c.blocking) +
                       " (expected -1 for a course expected to pass, an obstacle's index for one "
                       "expected to stop)");
    if (c.blocking >= 0 && c.obstacles[static_cast<std::size_t>(c.blocking)].passable)
      throw InputError(r.where("blocking") + " = " + std::to_string(c.blocking) +
                       " (that obstacle is passable)");
    const std::string scene = r.text("scene");
    if (scene != c.name + ".yaml")
      throw InputError(r.where("scene") + " = " + scene + " (expected " + c.name + ".yaml)");
    if (load_scenes) c.scene = load_scene((fs::path(dir) / scene).string());
    set.courses.push_back(std::move(c));
  }
  return set;
}

CourseSet read_course_set(const std::string& dir) {
  const std::string path = (fs::path(dir) / "courses.json").string();
  std::error_code ec;
  if (!fs::is_regular_file(path, ec))
    throw InputError("--courses = " + dir + " (no courses.json in it: make one with gridwalk courses)");
  return parse_course_set(read_file(path), path, dir);
}

}  // namespace gridwalk::sim
