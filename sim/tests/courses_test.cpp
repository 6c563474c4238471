#include "gridwalk/sim/courses.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "gridwalk/core/atomic_file.hpp"
#include "gridwalk/core/error.hpp"
#include "gridwalk/loco/robot_config.hpp"
#include "gridwalk/loco/robot_model.hpp"
#include "gridwalk/loco/step_planner.hpp"
#include "gridwalk/sim/gate_simulation.hpp"
#include "gridwalk/sim/sweep.hpp"

namespace gridwalk::sim {
namespace {

namespace fs = std::filesystem;

const RobotLimits& project_limits() {
  static const RobotLimits l = RobotLimits::of(GateSimOptions());
  return l;
}

bool within(double v, const double (&r)[2], double tol = 1e-9) {
  return v >= r[0] - tol && v <= r[1] + tol;
}

// The project's robot's limits as its planner has them: the lowest and narrowest postures, and
// the needs of an opening worked out by hand from them (two independent ways to say what passes).
TEST(CoursesTest, TheRobotsLimitsAreItsPlannersPostures) {
  const RobotLimits& l = project_limits();
  EXPECT_NEAR(l.lowest_height_m, 1.1015, 2e-3);
  EXPECT_NEAR(l.narrowest_width_m, 0.4333, 2e-3);
  EXPECT_NEAR(l.standing_height_m, 1.5133, 2e-3);
  EXPECT_NEAR(l.standard_width_m, 0.7633, 2e-3);
  EXPECT_EQ(l.postures.size(), 21u * 21u);
  // Standing, the narrowest needs its width plus twice the clearance and the sway (0.053 m).
  double narrow_margin = 0;
  for (const RobotLimits::Posture& p : l.postures)
    if (p.width == l.narrowest_width_m) narrow_margin = p.margin;
  EXPECT_NEAR(narrow_margin, 0.04 + 0.053, 2e-3);
  const double need = l.narrowest_width_m + 2 * narrow_margin;
  EXPECT_TRUE(l.passes(need + 1e-6, 1e9));
  EXPECT_FALSE(l.passes(need - 1e-3, 1e9));
  EXPECT_TRUE(l.passes(1e9, l.lowest_height_m + l.clearance_m + 1e-6));
  EXPECT_FALSE(l.passes(1e9, l.lowest_height_m + l.clearance_m - 1e-3));
  // The distribution's corner, 0.75 m wide and 1.25 m high at once, needs a posture both narrow
  // and low that the family does not have: low enough for 1.25 m, the narrowest needs more.
  double need_at_125 = 1e9;
  for (const RobotLimits::Posture& p : l.postures)
    if (p.height + l.clearance_m <= 1.25) need_at_125 = std::min(need_at_125, p.width + 2 * p.margin);
  std::printf("  narrowest opening at 1.25 m high: %.3f m\n", need_at_125);
  EXPECT_FALSE(l.passes(0.75, 1.25));
  EXPECT_GT(need_at_125, 0.75);
  EXPECT_TRUE(l.passes(need_at_125 + 1e-6, 1.25));
}

// Over 300 courses: every number within its range, positions as the distribution says, the
// impassable share near 0.2, passable obstacles passable by the robot's own postures with the
// spare and impassable ones by none.
TEST(CoursesTest, CoursesStayInTheDistributionAndTheirExpectationsHold) {
  const CourseDistribution d;
  const RobotLimits& l = project_limits();
  const std::vector<Course> courses = generate_courses(d, l, l, 7, 300);
  int blocked = 0, near = 0, far = 0;
  std::map<ObstacleKind, int> kinds;
  for (const Course& c : courses) {
    SCOPED_TRACE(c.name);
    ASSERT_GE(c.obstacles.size(), 1u);
    ASSERT_LE(c.obstacles.size(), 3u);
    EXPECT_TRUE(within(c.obstacles.front().x_front, d.first_x_m, 0.005));
    for (std::size_t i = 1; i < c.obstacles.size(); ++i)
      EXPECT_TRUE(within(c.obstacles[i].x_front - c.obstacles[i - 1].x_back, d.gap_m, 0.011));
    EXPECT_TRUE(within(c.friction, d.friction, 0.005));
    EXPECT_EQ(c.map_width_m, 3.0);
    EXPECT_GT(c.map_end_m, c.obstacles.back().x_back + l.length_m + l.safe_distance_m);
    EXPECT_EQ(c.setting, CourseSetting::kRoom);
    const double wall = c.back_wall_x_m - c.obstacles.back().x_back;
    EXPECT_TRUE(within(wall, d.wall_near_m, 0.006) || within(wall, d.wall_far_m, 0.006)) << wall;
    (wall < 8 ? near : far)++;
    EXPECT_GT(c.back_wall_x_m, c.map_end_m);
    blocked += !c.expect_pass();
    for (std::size_t i = 0; i < c.obstacles.size(); ++i) {
      const CourseObstacle& o = c.obstacles[i];
      ++kinds[o.kind];
      EXPECT_EQ(o.passable, static_cast<int>(i) != c.blocking);
      switch (o.kind) {
        case ObstacleKind::kBoard:
        case ObstacleKind::kTwoOpenings:
          if (o.passable) {
            EXPECT_TRUE(within(o.width, d.opening_width_m, 6e-4));
            EXPECT_TRUE(within(o.height, d.opening_height_m, 6e-4));
            EXPECT_TRUE(l.passes(o.width, o.height, d.passable_spare_m));
          } else {
            EXPECT_TRUE(within(o.width, d.blocked_width_m, 6e-4) ||
                        within(o.height, d.blocked_height_m, 6e-4));
            EXPECT_FALSE(l.passes(o.width, o.height));
          }
          EXPECT_LE(std::abs(o.center_y), d.opening_offset_m + 6e-4);
          if (o.kind == ObstacleKind::kTwoOpenings) {
            EXPECT_TRUE(within(o.small_width, d.small_width_m, 6e-4));
            EXPECT_TRUE(within(o.small_height, d.small_height_m, 6e-4));
            EXPECT_FALSE(l.passes(o.small_width, o.small_height));
            // Apart, and inside the board.
            EXPECT_GT(std::abs(o.small_center_y - o.center_y), 0.5 * (o.width + o.small_width));
            EXPECT_LE(std::abs(o.small_center_y) + 0.5 * o.small_width, 1.5);
          }
          break;
        case ObstacleKind::kBeam:
          EXPECT_TRUE(within(o.height, o.passable ? d.beam_bottom_m : d.blocked_beam_bottom_m, 6e-4));
          EXPECT_TRUE(within(o.x_back - o.x_front, d.beam_depth_m, 0.011));
          EXPECT_EQ(o.passable, l.passes(3.0, o.height));
          break;
        case ObstacleKind::kCorridor:
          EXPECT_TRUE(
              within(o.width, o.passable ? d.corridor_width_m : d.blocked_corridor_width_m, 6e-4));
          EXPECT_TRUE(within(o.x_back - o.x_front, d.corridor_length_m, 0.011));
          EXPECT_LE(std::abs(o.center_y), d.corridor_offset_m + 6e-4);
          EXPECT_EQ(o.passable, l.passes(o.width, 1e9));
          break;
        case ObstacleKind::kBlock:
          EXPECT_TRUE(within(o.width, o.passable ? d.block_room_m : d.blocked_room_m, 6e-4));
          EXPECT_NEAR(o.x_back - o.x_front, 0.3, 1e-9);
          EXPECT_EQ(o.passable, l.passes(o.width, 1e9));
          break;
      }
    }
  }
  // Binomial(300, 0.2): 60 +- 6.9.
  EXPECT_GT(blocked, 39);
  EXPECT_LT(blocked, 81);
  EXPECT_GT(near, 110);
  EXPECT_GT(far, 110);
  for (ObstacleKind k : all_obstacle_kinds()) EXPECT_GT(kinds[k], 80) << obstacle_kind_name(k);
}

// The scenes hold what the obstacles say: the board's opening is free and its board solid, a
// beam is solid at its height and free under it, a block leaves its room free.
TEST(CoursesTest, TheScenesAreTheObstacles) {
  const RobotLimits& l = project_limits();
  const std::vector<Course> courses = generate_courses(CourseDistribution(), l, l, 3, 60);
  for (const Course& c : courses) {
    for (const CourseObstacle& o : c.obstacles) {
      const double xm = 0.5 * (o.x_front + o.x_back);
      switch (o.kind) {
        case ObstacleKind::kBoard:
        case ObstacleKind::kTwoOpenings:
          EXPECT_FALSE(c.scene.inside_solid({xm, o.center_y, 0.5 * o.height}));
          EXPECT_TRUE(c.scene.inside_solid({xm, o.center_y, o.height + 0.02}));
          EXPECT_TRUE(c.scene.inside_solid({xm, o.center_y + 0.5 * o.width + 0.01, 0.5}) ||
                      (o.kind == ObstacleKind::kTwoOpenings &&
                       std::abs(o.center_y + 0.5 * o.width + 0.01 - o.small_center_y) <
                           0.5 * o.small_width));
          break;
        case ObstacleKind::kBeam:
          EXPECT_TRUE(c.scene.inside_solid({xm, 0.3, o.height + 0.01}));
          EXPECT_FALSE(c.scene.inside_solid({xm, 0.3, o.height - 0.01}));
          break;
        case ObstacleKind::kCorridor:
          EXPECT_FALSE(c.scene.inside_solid({xm, o.center_y, 1.0}));
          EXPECT_TRUE(c.scene.inside_solid({xm, o.center_y + 0.5 * o.width + 0.01, 1.0}));
          EXPECT_TRUE(c.scene.inside_solid({xm, o.center_y - 0.5 * o.width - 0.01, 1.0}));
          break;
        case ObstacleKind::kBlock:
          EXPECT_FALSE(c.scene.inside_solid({xm, o.center_y, 0.5}));
          EXPECT_TRUE(c.scene.inside_solid({xm, o.center_y - o.side * (0.5 * o.width + 0.01), 0.5}));
          break;
      }
    }
  }
}

TEST(CoursesTest, ACourseIsTheSameWhateverTheSetsSize) {
  const RobotLimits& l = project_limits();
  const std::vector<Course> a = generate_courses(CourseDistribution(), l, l, 11, 4);
  const std::vector<Course> b = generate_courses(CourseDistribution(), l, l, 11, 40);
  for (std::size_t i = 0; i < a.size(); ++i)
    EXPECT_EQ(format_scene(a[i].scene), format_scene(b[i].scene)) << i;
  const std::vector<Course> c = generate_courses(CourseDistribution(), l, l, 12, 4);
  EXPECT_NE(format_scene(a[0].scene), format_scene(c[0].scene));
}

TEST(CoursesTest, OpenCoursesHaveNoWallsAndATexturedSky) {
  CourseDistribution d;
  d.open_share = 1.0;
  const RobotLimits& l = project_limits();
  for (const Course& c : generate_courses(d, l, l, 5, 20)) {
    EXPECT_EQ(c.setting, CourseSetting::kOpen);
    EXPECT_EQ(c.scene.sky, Sky::kTextured);
    for (const Box& b : c.scene.boxes) EXPECT_LE(b.max.x(), c.obstacles.back().x_back + 1e-9);
  }
  // With a plain sky: the same courses (the draw does not depend on it), nothing beyond to range;
  // the sky is read back from the set's file.
  const std::vector<Course> textured = generate_courses(d, l, l, 5, 20);
  d.open_sky = Sky::kPlain;
  const std::vector<Course> plain = generate_courses(d, l, l, 5, 20);
  const fs::path dir = fs::temp_directory_path() / "gridwalk_courses_test_plain_sky";
  fs::remove_all(dir);
  CourseSet set;
  set.dir = dir.string();
  set.limits = set.reference = l;
  set.distribution = d;
  set.courses = plain;
  write_course_set(set);
  const CourseSet metadata = parse_course_set(read_file((dir / "courses.json").string()),
                                              "courses.json", dir.string(), false);
  ASSERT_EQ(metadata.courses.size(), plain.size());
  for (std::size_t i = 0; i < plain.size(); ++i) {
    EXPECT_EQ(plain[i].scene.sky, Sky::kPlain);
    EXPECT_EQ(metadata.courses[i].scene.sky, Sky::kPlain);
    ASSERT_EQ(plain[i].obstacles.size(), textured[i].obstacles.size());
    EXPECT_EQ(plain[i].obstacles.front().x_front, textured[i].obstacles.front().x_front);
  }
  fs::remove_all(dir);
}

// Written and read back: the same courses; the scenes parse as written.
TEST(CoursesTest, ASetRoundTripsThroughItsFolder) {
  const fs::path dir = fs::temp_directory_path() / "gridwalk_courses_test_roundtrip";
  fs::remove_all(dir);
  CourseSet set;
  set.dir = dir.string();
  set.seed = 21;
  set.limits = set.reference = project_limits();
  set.courses = generate_courses(set.distribution, set.limits, set.reference, 21, 12);
  write_course_set(set);
  const CourseSet back = read_course_set(dir.string());
  ASSERT_EQ(back.courses.size(), 12u);
  EXPECT_EQ(back.seed, 21u);
  for (std::size_t i = 0; i < 12; ++i) {
    const Course &a = set.courses[i], &b = back.courses[i];
    EXPECT_EQ(a.name, b.name);
    EXPECT_EQ(format_scene(a.scene), format_scene(b.scene));
    EXPECT_EQ(a.blocking, b.blocking);
    EXPECT_DOUBLE_EQ(a.map_end_m, b.map_end_m);
    EXPECT_DOUBLE_EQ(a.friction, b.friction);
    EXPECT_EQ(a.noise_seed, b.noise_seed);
    ASSERT_EQ(a.obstacles.size(), b.obstacles.size());
    for (std::size_t k = 0; k < a.obstacles.size(); ++k) {
      EXPECT_EQ(a.obstacles[k].kind, b.obstacles[k].kind);
      EXPECT_DOUBLE_EQ(a.obstacles[k].width, b.obstacles[k].width);
      EXPECT_DOUBLE_EQ(a.obstacles[k].height, b.obstacles[k].height);
    }
    const std::vector<std::string> args = simulate_args(back, b);
    ASSERT_EQ(args.size(), 10u);
    EXPECT_EQ(args[0], "--scene");
    EXPECT_EQ(args[1], (dir / (b.name + ".yaml")).string());
  }
  fs::remove_all(dir);
}

std::string course_error(const std::string& text) {
  try {
    parse_course_set(text, "C.json", "/nowhere", false);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(CoursesTest, BadCourseFilesAreNamed) {
  const RobotLimits& l = project_limits();
  CourseSet set;
  set.dir = (fs::temp_directory_path() / "gridwalk_courses_test_bad").string();
  set.limits = set.reference = l;
  set.courses = generate_courses(set.distribution, l, l, 2, 3);
  write_course_set(set);
  const std::string good = read_file(set.dir + "/courses.json");
  EXPECT_EQ(course_error(good), "");
  auto with = [&](const std::function<void(nlohmann::json&)>& f) {
    nlohmann::json j = nlohmann::json::parse(good);
    f(j);
    return course_error(j.dump());
  };
  EXPECT_NE(course_error("{").find("C.json: not JSON"), std::string::npos);
  EXPECT_NE(course_error("[]").find("C.json (expected an object)"), std::string::npos);
  EXPECT_NE(with([](nlohmann::json& j) { j["format"] = "x"; }).find("C.json.format = x"),
            std::string::npos);
  EXPECT_NE(with([](nlohmann::json& j) { j["courses"] = nlohmann::json::array(); })
                .find("C.json.courses"),
            std::string::npos);
  EXPECT_NE(with([](nlohmann::json& j) { j["courses"][1]["friction"] = "high"; })
                .find("C.json.courses[1].friction = \"high\" (expected a finite number)"),
            std::string::npos);
  EXPECT_NE(with([](nlohmann::json& j) { j["courses"][0]["name"] = "../x"; })
                .find("C.json.courses[0].name = ../x"),
            std::string::npos);
  EXPECT_NE(with([](nlohmann::json& j) { j["courses"][2]["name"] = j["courses"][0]["name"]; })
                .find("(twice)"),
            std::string::npos);
  EXPECT_NE(with([](nlohmann::json& j) { j["courses"][0]["obstacles"][0]["kind"] = "wall"; })
                .find("obstacle kind = wall"),
            std::string::npos);
  EXPECT_NE(with([](nlohmann::json& j) {
              j["courses"][0]["expected"] = "stop";
              j["courses"][0]["blocking"] = -1;
            }).find("C.json.courses[0].blocking = -1"),
            std::string::npos);
  EXPECT_NE(with([](nlohmann::json& j) { j["courses"][0]["blocking"] = 7; })
                .find("C.json.courses[0].blocking = 7 (expected an integer -1 to"),
            std::string::npos);
  EXPECT_NE(with([](nlohmann::json& j) { j["courses"][1]["sky"] = "cloudy"; })
                .find("C.json.courses[1].sky = cloudy (expected plain or textured)"),
            std::string::npos);
  EXPECT_NE(with([](nlohmann::json& j) { j["courses"][0].erase("map_end_m"); })
                .find("C.json.courses[0].map_end_m: missing"),
            std::string::npos);
  // A scene the set names but that is missing.
  fs::remove(set.dir + "/course_001.yaml");
  try {
    read_course_set(set.dir);
    ADD_FAILURE() << "read a set with a scene missing";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("course_001.yaml"), std::string::npos) << e.what();
  }
  fs::remove_all(set.dir);
  try {
    read_course_set(set.dir);
    ADD_FAILURE() << "read a folder without courses.json";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no courses.json"), std::string::npos) << e.what();
  }
}

// --- judging a run ------------------------------------------------------------------------------

Course two_board_course(int blocking) {
  Course c;
  c.name = "c";
  CourseObstacle a, b;
  a.x_front = 4.0;
  a.x_back = 4.05;
  b.x_front = 7.0;
  b.x_back = 7.05;
  b.passable = blocking != 1;
  a.passable = blocking != 0;
  c.obstacles = {a, b};
  c.blocking = blocking;
  return c;
}

RunFacts ran(double rear, double front, double clearance = 0.05) {
  RunFacts f;
  f.has_summary = f.has_exit = true;
  f.exit_code = 0;
  f.final_rear_x_m = rear;
  f.final_front_x_m = front;
  f.min_clearance_m = clearance;
  return f;
}

TEST(SweepTest, EachOutcomeIsJudgedFromTheRun) {
  const Course pass = two_board_course(-1), stop = two_board_course(1);
  EXPECT_EQ(judge_course(pass, ran(7.3, 7.9)).outcome, RunOutcome::kPassed);
  EXPECT_EQ(judge_course(pass, ran(7.3, 7.9)).obstacles_passed, 2);
  RunFacts early = ran(5.0, 5.6);
  early.stopped = true;
  early.stop_reason = "no posture passes at x = 7 m";
  early.stop_x_m = 7.0;
  EXPECT_EQ(judge_course(pass, early).outcome, RunOutcome::kWrongStop);
  EXPECT_EQ(judge_course(stop, early).outcome, RunOutcome::kStopped);
  // Stopped before the blocking board, but the reason names another place.
  RunFacts vague = early;
  vague.stop_x_m = 5.9;
  EXPECT_EQ(judge_course(stop, vague).outcome, RunOutcome::kWrongStop);
  EXPECT_NE(judge_course(stop, vague).note.find("the stop names x = 5.9 m"), std::string::npos);
  // Stopped before a passable board that comes before the blocking one.
  RunFacts first = ran(3.0, 3.6);
  first.stopped = true;
  first.stop_x_m = 4.0;
  EXPECT_EQ(judge_course(stop, first).outcome, RunOutcome::kWrongStop);
  EXPECT_EQ(judge_course(stop, ran(7.3, 7.9)).outcome, RunOutcome::kWrongPass);
  RunFacts touched = ran(7.3, 7.9);
  touched.contacts = 12;
  EXPECT_EQ(judge_course(pass, touched).outcome, RunOutcome::kTouched);
  EXPECT_EQ(judge_course(pass, ran(7.3, 7.9, 0.015)).outcome, RunOutcome::kTouched);
  RunFacts fell = touched;
  fell.fell = true;
  EXPECT_EQ(judge_course(pass, fell).outcome, RunOutcome::kFell);
  RunFacts failed;
  failed.has_exit = true;
  failed.exit_code = 2;
  failed.error = "gridwalk: error: bad";
  EXPECT_EQ(judge_course(pass, failed).outcome, RunOutcome::kError);
  EXPECT_NE(judge_course(pass, failed).note.find("gridwalk: error: bad"), std::string::npos);
  EXPECT_EQ(judge_course(pass, RunFacts()).note, "not run");
}

// In the open with a plain sky, a stop at the next obstacle whose reason says the map never saw
// the space there free is right; anywhere else, with another reason, or with a textured sky it
// is not.
TEST(SweepTest, AStopWhereNothingBeyondCanBeRangedIsRightUnderAPlainSky) {
  Course pass = two_board_course(-1), stop = two_board_course(1);
  for (Course* c : {&pass, &stop}) {
    c->setting = CourseSetting::kOpen;
    c->scene.sky = Sky::kPlain;
  }
  RunFacts unseen = ran(3.0, 3.6);
  unseen.stopped = true;
  unseen.stop_x_m = 4.0;
  unseen.stop_reason = std::string("no posture passes at x = 4 m: ...; of the cells it needs "
                                   "there, 40 are not free: 2 seen occupied, 0 hidden behind "
                                   "surfaces, 38 never seen (") +
                       loco::kNotSeenFreeWords + ")";
  EXPECT_EQ(judge_course(pass, unseen).outcome, RunOutcome::kStopped);
  EXPECT_NE(judge_course(pass, unseen).note.find("plain sky"), std::string::npos);
  EXPECT_EQ(judge_course(stop, unseen).outcome, RunOutcome::kStopped);  // before the blocking one
  RunFacts elsewhere = unseen;
  elsewhere.stop_x_m = 5.5;  // not at the board it has not passed
  EXPECT_EQ(judge_course(pass, elsewhere).outcome, RunOutcome::kWrongStop);
  RunFacts seen = unseen;
  seen.stop_reason = "no posture passes at x = 4 m: the widest run free up to there is 0.5 m";
  EXPECT_EQ(judge_course(pass, seen).outcome, RunOutcome::kWrongStop);
  RunFacts second = ran(5.0, 5.6);  // past the first board, stopped at the second
  second.stopped = true;
  second.stop_x_m = 7.0;
  second.stop_reason = unseen.stop_reason;
  EXPECT_EQ(judge_course(pass, second).outcome, RunOutcome::kStopped);
  EXPECT_EQ(judge_course(pass, second).obstacles_passed, 1);
  Course textured = pass;
  textured.scene.sky = Sky::kTextured;
  EXPECT_EQ(judge_course(textured, unseen).outcome, RunOutcome::kWrongStop);
  Course room = pass;
  room.setting = CourseSetting::kRoom;
  EXPECT_EQ(judge_course(room, unseen).outcome, RunOutcome::kWrongStop);
  RunFacts touched = unseen;
  touched.contacts = 3;
  EXPECT_EQ(judge_course(pass, touched).outcome, RunOutcome::kTouched);
}

TEST(SweepTest, BadRunRecordsAreNamed) {
  auto error_of = [](const std::string& text) {
    try {
      parse_run_summary(text, "S.json");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error_of("nope").find("S.json: not JSON"), std::string::npos);
  EXPECT_NE(error_of("{}").find("S.json.fell: missing"), std::string::npos);
  EXPECT_NE(error_of("{\"fell\": 3}").find("S.json.fell = 3 (expected true or false)"),
            std::string::npos);
  RunFacts f;
  try {
    parse_run_exit("{\"exit_code\": 1.5, \"wall_time_s\": 1, \"error\": \"\"}", "E.json", &f);
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("E.json.exit_code = 1.5"), std::string::npos);
  }
}

// JVRC-1's courses: the distribution's heights and widths mapped by its planner's postures (the
// file comment of courses.hpp), and its own limits make the expectations right.
TEST(CoursesTest, AnotherRobotsCoursesScaleWithWhatItCanDo) {
  const std::string urdf = std::string(GRIDWALK_SHARED_DIR) + "/datasets/jvrc1/urdf/jvrc1.urdf";
  if (!fs::exists(urdf)) GTEST_SKIP() << "needs JVRC-1 at " << urdf << " (../shared/datasets/jvrc1)";
  GateSimOptions o;
  o.robot_urdf = urdf;
  const loco::RobotModel model = loco::RobotModel::load(urdf);
  apply_robot_config(
      loco::RobotConfig::load(std::string(GRIDWALK_SOURCE_DIR) + "/datasets/robots/jvrc1.yaml"),
      model, &o);
  const RobotLimits j = RobotLimits::of(o), &ref = project_limits();
  EXPECT_GT(j.standing_height_m, ref.standing_height_m);  // a taller robot that ducks less
  const CourseDistribution d;
  const std::vector<Course> courses = generate_courses(d, j, ref, 4, 80);
  const double hs = j.standing_height_m / ref.standing_height_m;
  const double ws = j.standard_width_m / ref.standard_width_m;
  int beams = 0;
  for (const Course& c : courses) {
    for (const CourseObstacle& ob : c.obstacles) {
      EXPECT_EQ(ob.passable, ob.kind == ObstacleKind::kBeam ? j.passes(3.0, ob.height)
                             : ob.kind == ObstacleKind::kBoard ||
                                     ob.kind == ObstacleKind::kTwoOpenings
                                 ? j.passes(ob.width, ob.height)
                                 : j.passes(ob.width, 1e9));
      if (ob.kind != ObstacleKind::kBeam) continue;
      ++beams;
      const double(&r)[2] = ob.passable ? d.beam_bottom_m : d.blocked_beam_bottom_m;
      const double lo = j.lowest_height_m + (r[0] - ref.lowest_height_m) * hs;
      const double hi = j.lowest_height_m + (r[1] - ref.lowest_height_m) * hs;
      EXPECT_GE(ob.height, lo - 6e-4);
      EXPECT_LE(ob.height, hi + 6e-4);
    }
    for (const CourseObstacle& ob : c.obstacles) {
      if (ob.kind != ObstacleKind::kCorridor || !ob.passable) continue;
      EXPECT_GE(ob.width, j.narrowest_width_m + (0.8 - ref.narrowest_width_m) * ws - 6e-4);
      EXPECT_LE(ob.width, j.narrowest_width_m + (1.2 - ref.narrowest_width_m) * ws + 6e-4);
    }
  }
  EXPECT_GT(beams, 10);
}

}  // namespace
}  // namespace gridwalk::sim
