// Movable space and step planning (paper IV-B) on free-space grids made from known boards.
#include "gridwalk/loco/step_planner.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <tuple>
#include <utility>
#include <vector>

#include "gridwalk/core/error.hpp"
#include "gridwalk/loco/robot_config.hpp"
#include "gridwalk/loco/silhouette.hpp"

namespace gridwalk::loco {
namespace {

struct Board {
  double x, thickness, opening_width, opening_height, opening_center_y;
};

// The paper's map (x 3.5 to 10.5 m, y -1 to 1 m, z 0 to 1.7 m at 2 cm) with the boards' cells
// and the floor's row not free, everything else free; nothing blocks before 3.5 m.
FreeSpaceGrid grid_with(const std::vector<Board>& boards) {
  FreeSpaceGrid g;
  g.resolution = 0.02;
  g.origin = Eigen::Vector3d(3.51, -0.99, 0.01);
  g.size = Eigen::Vector3i(350, 100, 85);
  g.prior_free_below_x = 3.5;
  g.free.assign(static_cast<std::size_t>(g.size.prod()), 1);
  for (int k = 0; k < g.size.z(); ++k) {
    for (int j = 0; j < g.size.y(); ++j) {
      for (int i = 0; i < g.size.x(); ++i) {
        const Eigen::Vector3d p = g.origin + g.resolution * Eigen::Vector3d(i, j, k);
        bool solid = k == 0;
        for (const Board& b : boards) {
          if (p.x() < b.x || p.x() > b.x + b.thickness) continue;
          const bool in_opening = std::abs(p.y() - b.opening_center_y) < 0.5 * b.opening_width &&
                                  p.z() < b.opening_height;
          solid = solid || !in_opening;
        }
        if (solid) g.free[static_cast<std::size_t>(i + g.size.x() * (j + g.size.y() * k))] = 0;
      }
    }
  }
  return g;
}

std::vector<Board> paper_boards() {
  return {{4.0, 0.05, 1.0, 1.2, 0.0}, {7.0, 0.05, 0.8, 1.6, 0.0}, {10.0, 0.05, 0.8, 1.6, 0.0}};
}

TEST(MovableSpaceTest, FreeHeightAndWidthOfABoard) {
  const FreeSpaceGrid g = grid_with({{4.0, 0.05, 1.0, 1.2, 0.3}});
  const SpaceQuery q;
  // In the board's slice: the opening's height over a band inside it, its width up to a height.
  EXPECT_NEAR(free_height(g, q, 4.02, 0.3, 0.5), 1.2, 0.02);
  EXPECT_NEAR(free_height(g, q, 4.02, 0.3, 1.2), 0.10, 1e-9);  // the band reaches the board
  const auto [left, right] = free_interval(g, q, 4.02, 0.3, 1.0);
  EXPECT_NEAR(left, 0.8, 0.02);
  EXPECT_NEAR(right, -0.2, 0.02);
  const auto [l2, r2] = free_interval(g, q, 4.02, 0.3, 1.3);  // above the opening: nothing
  EXPECT_LE(l2 - r2, 1e-9);
  // Before the map, a priori free over the map's span; past the map, not free.
  EXPECT_NEAR(free_height(g, q, 2.0, 0.0, 0.6), 1.70, 1e-9);  // the grid's top
  EXPECT_NEAR(free_height(g, q, 11.0, 0.0, 0.6), 0.10, 1e-9);
  EXPECT_TRUE(g.free_at(Eigen::Vector3d(5, 0, 1)));
  EXPECT_FALSE(g.free_at(Eigen::Vector3d(4.02, 0.9, 0.5)));
}

class PlannerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    model_ = new RobotModel(RobotModel::load(GRIDWALK_ROBOT_URDF));
    generator_ = new PatternGenerator(*model_);
    planner_ = new StepPlanner(*generator_);
  }
  static void TearDownTestSuite() {
    delete planner_;
    delete generator_;
    delete model_;
  }
  // Walks the planner alone: each plan's first step is taken, then it plans again.
  static std::vector<PlannedStep> walk(const FreeSpaceGrid& g, StepPlan* last, double goal,
                                       bool check_transitions = false,
                                       const PlannerState& start = PlannerState(),
                                       double profile_bin_m = -1) {
    PlannerOptions o = planner_->options();
    o.check_transitions = check_transitions;
    if (profile_bin_m >= 0) o.profile_bin_m = profile_bin_m;
    std::vector<PlannedStep> taken;
    PlannerState s = start;
    const StepPlanner planner(*generator_, [&] {
      o.goal_x_m = goal;
      return o;
    }());
    for (int i = 0; i < 200; ++i) {
      *last = planner.plan(s, g);
      if (last->steps.empty()) break;
      const PlannedStep& p = last->steps.front();
      taken.push_back(p);
      (p.spec.foot == Foot::kLeft ? s.left : s.right) = p.spec.to;
      s.next_foot = p.spec.foot == Foot::kLeft ? Foot::kRight : Foot::kLeft;
      s.duck = p.duck;
      s.narrow = p.narrow;
      if ((last->stop || last->goal_reached) && last->steps.size() == 1) break;
    }
    return taken;
  }
  static RobotModel* model_;
  static PatternGenerator* generator_;
  static StepPlanner* planner_;
};
RobotModel* PlannerTest::model_ = nullptr;
PatternGenerator* PlannerTest::generator_ = nullptr;
StepPlanner* PlannerTest::planner_ = nullptr;

TEST_F(PlannerTest, PostureFamilySpansTheGates) {
  const StepPlanner& p = *planner_;
  PlannerOptions po = p.options();
  po.profile_bin_m = 0.04;
  const StepPlanner profiled(*generator_, po);
  const int L = p.levels();
  const PostureLevel& standard = p.level(0, 0);
  EXPECT_NEAR(standard.width, 0.763, 0.01);
  // 1.50 m with the head level; view control pitches it down while walking, which raises the
  // back of the head by about 1 cm.
  EXPECT_NEAR(standard.height, 1.51, 0.01);
  std::printf("standard %.3f x %.3f m, lowest %.3f m high, narrowest %.3f m wide\n", standard.width,
              standard.height, p.level(L, 0).height, p.level(0, L).width);
  // Low enough for the 1.2 m opening and narrow enough for the 0.8 m one, with the clearance
  // and the sway.
  const PlannerOptions& o = p.options();
  EXPECT_LT(p.level(L, 0).height, 1.2 - o.clearance_m);
  EXPECT_LT(p.level(0, L).width, 0.8 - 2 * p.lateral_margin(p.level(0, L)));
  // The profiles along the path: back to front without gaps over the box, the highest part
  // the box's height. Ducked and bent, the back (the hips) is far below the head ahead.
  for (int d = 0; d <= L; d += 5) {
    for (int n = 0; n <= L; n += 5) {
      const PostureLevel& q = profiled.level(d, n);
      ASSERT_TRUE(p.level(d, n).profile.empty());  // boxes by default
      EXPECT_EQ(q.height, p.level(d, n).height);
      ASSERT_FALSE(q.profile.empty());
      EXPECT_NEAR(q.profile.front().back, q.back, 1e-12);
      EXPECT_NEAR(q.profile.back().front, q.front, 1e-12);
      double highest = 0;
      for (std::size_t i = 0; i < q.profile.size(); ++i) {
        highest = std::max(highest, q.profile[i].height);
        EXPECT_GT(q.profile[i].front, q.profile[i].back);
        if (i > 0) {
          EXPECT_NEAR(q.profile[i].back, q.profile[i - 1].front, 1e-12);
        }
      }
      EXPECT_NEAR(highest, q.height, 1e-12) << d << " " << n;
    }
  }
  const PostureLevel& low = profiled.level(L, 0);
  std::printf("lowest: %zu parts from %.3f m (%.3f m high) to %.3f m (%.3f m high)\n",
              low.profile.size(), low.back, low.profile.front().height, low.front,
              low.profile.back().height);
  EXPECT_LT(low.profile.front().height, low.height - 0.4);
  for (int k = 1; k <= L; ++k) {
    EXPECT_LT(p.level(k, 0).height, p.level(k - 1, 0).height) << k;
    EXPECT_LT(p.level(0, k).width, p.level(0, k - 1).width) << k;
    EXPECT_LE(p.level(k, 0).step_length, p.level(k - 1, 0).step_length) << k;
  }
}

// With a gaze the planner's silhouettes hold the head turned either way up to its maximum: each
// is checked against the silhouette of the posture itself with the head turned (the view
// control's neck, at the nod's extremes), at the turns sampled and between them, and they hold
// the untouched ones.
TEST_F(PlannerTest, TheSilhouettesCoverTheHeadTurnedByTheGaze) {
  PatternOptions po;
  po.view_gaze_max_rad = 0.3;
  po.view_nod_rad = 0.12;
  const PatternGenerator gazing(*model_, po);
  PatternOptions plain_options = po;
  plain_options.view_gaze_max_rad = 0;
  const PatternGenerator plain(*model_, plain_options);
  const StepPlanner with_gaze(gazing, planner_->options()), without(plain, planner_->options());
  const int L = with_gaze.levels();
  const int head_yaw = model_->require_joint("HEAD_Y"),
            chest_yaw = model_->require_joint("CHEST_Y");
  double grown = 0;
  for (const int d : {0, L}) {
    for (const int n : {0, L}) {
      const PostureLevel &a = without.level(d, n), &b = with_gaze.level(d, n);
      // The turns sampled (0, +-0.15, +-0.3 rad) and between them: within 1 mm.
      for (const double gaze : {-0.3, -0.22, -0.15, -0.07, 0.07, 0.15, 0.22, 0.3}) {
        for (const double nod : {0.0, 1.0}) {
          Posture q = gazing.balanced_posture(b.waist_height, b.upper);
          q.q[head_yaw] = gaze;
          gazing.apply_view_control(&q, nod);
          // The neck: the gaze less the chest's twist, within its limits (folded, the chest is
          // twisted so far that the neck cannot turn the head 0.3 rad further right).
          const JointInfo& neck = model_->joints()[static_cast<std::size_t>(head_yaw)];
          EXPECT_NEAR(q.q[head_yaw], std::clamp(gaze - q.q[chest_yaw], neck.lower, neck.upper),
                      1e-12);
          const Silhouette s = silhouette(*model_, q, 0.0);
          const Eigen::Vector3d& at = q.X_WB.translation();
          EXPECT_LE(s.height, b.height + 1e-3);
          EXPECT_LE(s.left + at.y(), b.left + 1e-3);
          EXPECT_GE(s.right + at.y(), b.right - 1e-3);
          EXPECT_LE(s.front + at.x(), b.front + 1e-3);
          EXPECT_GE(s.back + at.x(), b.back - 1e-3);
        }
      }
      EXPECT_GE(b.height, a.height - 1e-12);
      EXPECT_GE(b.left, a.left - 1e-12);
      EXPECT_LE(b.right, a.right + 1e-12);
      EXPECT_GE(b.front, a.front - 1e-12);
      EXPECT_LE(b.back, a.back + 1e-12);
      grown = std::max({grown, b.front - a.front, b.left - a.left, a.right - b.right,
                        a.back - b.back, b.height - a.height});
    }
  }
  std::printf("the head turned 0.3 rad reaches %.1f mm further\n", 1e3 * grown);
  EXPECT_GT(grown, 0.003);
}

// Step k of a walk at level p (the right sole first), its sole to x, asking the pattern for
// the mass point at `ask`.
StepSpec level_step(const PostureLevel& p, int k, double x, double ask) {
  StepSpec s;
  s.foot = k % 2 ? Foot::kLeft : Foot::kRight;
  s.to = Eigen::Vector3d(x, k % 2 ? 0.095 : -0.095, 0);
  s.waist_height = ask;
  s.upper_body = p.upper;
  return s;
}

// A step leaves the soles half a step apart along the path: the leading shin and toes are
// further on than with the soles side by side. Walked at each level (six steps of the level's
// length), the body's front over every step stays within the level's front past the step's end
// mid-soles point (the planner's box: x1 + front) to 3 mm; with the soles side by side alone (the
// balanced posture, nodding) the walk is 0.03 m or more further on upright. Two steps in place
// after them keep the stagger and sway the body along the path toward each support sole too (the
// sway gain of its half step): upright it reaches up to 0.07 m past the front, which the
// silhouettes leave out (the stop's safe distance, 0.15 m, holds it).
TEST_F(PlannerTest, TheSilhouettesCoverTheLeadingSoleAsAStepLeavesIt) {
  PatternOptions po;
  po.view_nod_rad = 0.12;
  const PatternGenerator g(*model_, po);
  const StepPlanner planner(g, planner_->options());
  const int L = planner.levels();
  double upright_short = 0, in_place_past = 0;
  for (const auto& [d, n] : std::vector<std::pair<int, int>>{{0, 0}, {0, L}, {L / 2, L / 2},
                                                            {L, 0}, {L, L / 2}}) {
    const PostureLevel& p = planner.level(d, n);
    WalkPlan w;
    w.waist_height = p.waist_height;
    w.posture = p.upper;
    std::vector<double> end_mid;  // the mid-soles point's x as each step ends
    double last = 0, other = 0;
    for (int k = 0; k < 8; ++k) {
      const double x = k < 6 ? p.step_length * (k + 1) : other;  // the last two in place
      w.steps.push_back(level_step(p, k, x, p.waist_height));
      other = last;
      last = x;
      end_mid.push_back(0.5 * (x + other));
    }
    const Pattern pattern = g.generate(w);
    double walking = -1e9, in_place = -1e9;  // the body's front past the step's end mid-soles
    for (const PatternSample& s : pattern.samples) {
      if (s.step < 1) continue;
      const double r = silhouette(*model_, s.posture, 0.0).front +
                       s.posture.X_WB.translation().x() - end_mid[static_cast<std::size_t>(s.step)];
      double& reach = s.step < 6 ? walking : in_place;
      reach = std::max(reach, r);
    }
    double side_by_side = -1e9;
    for (const double nod : {0.0, 1.0}) {
      Posture b = g.balanced_posture(p.waist_height, p.upper);
      g.apply_view_control(&b, nod);
      side_by_side = std::max(side_by_side,
                              silhouette(*model_, b, 0.0).front + b.X_WB.translation().x());
    }
    std::printf("level %d/%d: front %.4f m; walked %.4f m, in place %.4f m; soles side by side "
                "%.4f m\n",
                d, n, p.front, walking, in_place, side_by_side);
    EXPECT_LE(walking, p.front + 0.003) << d << "/" << n;
    if (d == 0) upright_short = std::max(upright_short, walking - side_by_side);
    in_place_past = std::max(in_place_past, in_place - p.front);
  }
  EXPECT_GT(upright_short, 0.03);
  EXPECT_GT(in_place_past, 0.03);
  EXPECT_LT(in_place_past, 0.08);
}

// The planner fits each level's silhouette (the balanced posture, the
// whole body's mass centre at z_c, the head's nods) to the free space, and the steps ask the
// pattern for z_c; but the pattern places the waist by the standing posture's CoM offset in the
// waist frame, and ducked, the knees' bend raises the legs' mass towards the waist, so the
// robot walks higher than its silhouette (a head under a beam kept 0.013 - 0.020 m where the
// planner kept 0.04 m). Walked from standing, six steps at the level: the highest box corner
// less the silhouette's top is the walked posture's rise (PatternGenerator::walked_posture's
// waist over the balanced one's, a second way) within 4 mm, and asking for z_c less the rise
// the robot walks its silhouette within 6 mm. The steps ask so (PostureLevel::walk_height)
// where the legs reach it with the soles staggered either way and the body swayed along over
// them (at half the levels' depth at least), else for less of it, by quarters: so low, a step in
// place from staggered soles takes the rear ankle past its limit.
TEST_F(PlannerTest, TheDuckedRobotWalksHigherThanItsSilhouetteByTheWalkedRise) {
  PatternOptions po;
  po.view_nod_rad = 0.12;
  const PatternGenerator g(*model_, po);
  const StepPlanner planner(g, planner_->options());
  const int L = planner.levels();
  auto walked_top = [&](const PostureLevel& p, double ask) {
    WalkPlan w;
    for (int k = 0; k < 6; ++k) w.steps.push_back(level_step(p, k, 0.15 * (k + 1), ask));
    const Pattern pattern = g.generate(w);
    double top = -1e9;
    for (const PatternSample& s : pattern.samples)
      if (s.step >= 2) top = std::max(top, silhouette(*model_, s.posture, 0.0).height);
    return top;  // past the way down
  };
  double lowest_rise = 0;
  for (const int d : {0, L / 2, L}) {
    for (const int n : {0, L}) {
      const PostureLevel& p = planner.level(d, n);
      const double rise = g.walked_posture(p.waist_height, p.upper).X_WB.translation().z() -
                          g.balanced_posture(p.waist_height, p.upper).X_WB.translation().z();
      const double asked = walked_top(p, p.waist_height);
      const double compensated = walked_top(p, p.waist_height - rise);
      const double as_planned = walked_top(p, p.walk_height);
      std::printf("level %d/%d: silhouette %.4f m; walked %.4f m (rise %.4f m); asked for z_c "
                  "less the rise %.4f m; as the steps ask (%.4f m less) %.4f m\n",
                  d, n, p.height, asked, rise, compensated, p.waist_height - p.walk_height,
                  as_planned);
      EXPECT_NEAR(asked - p.height, rise, 0.004) << d << "/" << n;
      EXPECT_NEAR(compensated, p.height, 0.006) << d << "/" << n;
      // The steps ask for z_c less the rise where the staggered legs reach it, else less a
      // quarter of it fewer.
      const bool full = std::abs(p.waist_height - rise - p.walk_height) < 1e-12;
      const double quarters = 4 * (p.waist_height - p.walk_height) / rise;
      EXPECT_NEAR(quarters, std::round(quarters), 1e-9) << d << "/" << n;
      if (full) {
        EXPECT_NEAR(as_planned, p.height, 0.006) << d << "/" << n;
      }
      if (d == L / 2) {
        EXPECT_TRUE(full) << d << "/" << n;
      }
      if (d == L) lowest_rise = std::max(lowest_rise, rise);
    }
  }
  EXPECT_GT(lowest_rise, 0.03);
}

// The knees' effort limits bound the lowest posture: JVRC-1's 100 N m knees (62 kg) let the mass
// point go down only a few centimetres, where a knee holding the whole weight on one leg needs
// 85 % of its limit; the project's robot's 300 N m knees leave the configured lowest as it is.
// The bound is checked against the statics a second way: at the bound, the knee's torque from
// the model's weight and CoM equals the share (1 %), and 2 cm lower it is over it.
TEST_F(PlannerTest, TheKneesEffortLimitsBoundTheLowestPosture) {
  EXPECT_DOUBLE_EQ(planner_->waist_drop(), planner_->options().lowest_waist_drop_m);
  EXPECT_NE(planner_->lowest_limit().find("the configured lowest"), std::string::npos)
      << planner_->lowest_limit();
  const std::string urdf = std::string(GRIDWALK_SHARED_DIR) + "/datasets/jvrc1/urdf/jvrc1.urdf";
  if (!std::filesystem::exists(urdf)) GTEST_SKIP() << urdf << " not found (../shared is absent)";
  RobotModel model = RobotModel::load(urdf);
  const RobotConfig c =
      RobotConfig::load(std::string(GRIDWALK_SOURCE_DIR) + "/datasets/robots/jvrc1.yaml");
  PatternOptions po;
  c.apply(&po);
  PlannerOptions q;
  c.apply(&q);
  PatternGenerator g(model, po);
  const StepPlanner p(g, q);
  const double z_std = g.standard_waist_height();
  std::printf(
      "  jvrc1: lowest waist drop %.3f m of %.3f m (mass point at %.3f m), lowest %.3f m "
      "high: %s\n",
      p.waist_drop(), q.lowest_waist_drop_m, z_std - p.waist_drop(), p.level(p.levels(), 0).height,
      p.lowest_limit().c_str());
  EXPECT_GT(p.waist_drop(), 0.01);
  EXPECT_LT(p.waist_drop(), 0.5 * q.lowest_waist_drop_m);
  EXPECT_NE(p.lowest_limit().find("L_KNEE 100 N m"), std::string::npos) << p.lowest_limit();
  EXPECT_NEAR(p.level(p.levels(), 0).waist_height, z_std - p.waist_drop(), 1e-12);
  // The knee's static torque in single support, from the whole weight at the CoM's x.
  const auto share = [&](double drop) {
    const RobotState at(
        model, g.balanced_posture(z_std - drop, {{q.chest_pitch_joint, q.lowest_chest_pitch_rad}}));
    const int knee = model.require_joint("L_KNEE");
    const Eigen::Vector3d k =
        at.link_pose(model.require_link(model.joints()[knee].child_link)).translation();
    return model.mass() * 9.81 * std::abs(at.com().x() - k.x()) / model.joints()[knee].effort;
  };
  EXPECT_NEAR(share(p.waist_drop()), q.knee_effort_share, 0.01);
  EXPECT_GT(share(p.waist_drop() + 0.02), q.knee_effort_share);
}

// The sway the planner keeps room for (the linear inverted pendulum's periodic solution for a
// ZMP alternating between the soles) against the sway of the preview controller's mass point
// and of the waist in the generator's pattern, straight walks at the standard and the lowest
// waist, the soles at the standard spacing and 0.27 m apart (a steering step's).
TEST_F(PlannerTest, TheSwayKeptIsThePatternsSway) {
  const StepPlanner& p = *planner_;
  const PlannerOptions& o = p.options();
  const int L = p.levels();
  for (const int duck : {0, L}) {
    for (const double spacing : {o.foot_spacing_m, 0.27}) {
      const PostureLevel& level = p.level(duck, 0);
      WalkPlan plan;
      plan.waist_height = level.waist_height;
      plan.posture = level.upper;
      plan.view_control = false;
      plan.left_start = Eigen::Vector3d(0, 0.5 * spacing, 0);
      plan.right_start = Eigen::Vector3d(0, -0.5 * spacing, 0);
      for (int k = 0; k < 12; ++k) {
        StepSpec st;
        st.foot = k % 2 == 0 ? Foot::kRight : Foot::kLeft;
        st.to = Eigen::Vector3d(0.1 * (k + 1), (k % 2 == 0 ? -0.5 : 0.5) * spacing, 0);
        st.waist_height = level.waist_height;
        st.upper_body = level.upper;
        plan.steps.push_back(st);
      }
      const Pattern pat = generator_->generate(plan);
      // Steps 4 to 8: the periodic sway.
      double com = 0, waist = 0;
      for (const PatternSample& s : pat.samples) {
        if (s.step < 4 || s.step > 8) continue;
        com = std::max(com, std::abs(s.com_plan.y[0]));
        waist = std::max(waist, std::abs(s.posture.X_WB.translation().y()));
      }
      const double kept = p.lateral_margin(level, 0.5 * spacing) - o.clearance_m - o.lateral_sway_m;
      std::printf(
          "z_c %.3f m, soles %.2f m apart: sway kept %.4f m, mass point %.4f m, waist %.4f m\n",
          level.waist_height, spacing, kept, com, waist);
      // The square wave's solution bounds the pattern's (its ZMP moves over the double support);
      // the waist follows the mass point within the extra margin.
      EXPECT_GE(kept, com) << duck << " " << spacing;
      EXPECT_LT(kept, com + 0.002) << duck << " " << spacing;
      EXPECT_LT(waist, kept + o.lateral_sway_m) << duck << " " << spacing;
    }
  }
  // Ducked with the soles apart it is 0.09 m: the constant 0.05 m kept before let an arm pass
  // 4 mm from a board.
  EXPECT_GT(p.lateral_margin(p.level(L, 0), 0.135) - o.clearance_m, 0.09);
}

TEST_F(PlannerTest, ThePapersGatesFromTheTrueFreeSpace) {
  StepPlan last;
  const std::vector<PlannedStep> steps =
      walk(grid_with(paper_boards()), &last,
           10.5 - planner_->front() - planner_->options().safe_distance_m - 0.01);
  ASSERT_FALSE(steps.empty());
  EXPECT_TRUE(last.goal_reached);
  EXPECT_FALSE(last.stop) << last.stop_reason;
  const PlannerOptions& o = planner_->options();
  double lowest_at_gate1 = 9, narrowest_at_gate2 = 9, height_between = 0, width_at_gate1 = 0;
  for (const PlannedStep& s : steps) {
    EXPECT_LE(s.robot_height, s.free_height - o.clearance_m + 1e-9) << "x " << s.x;
    const double margin =
        planner_->lateral_margin(planner_->level(s.duck, s.narrow), 0.5 * planner_->min_spacing());
    EXPECT_LE(s.robot_width, s.free_width - 2 * margin + 1e-9) << "x " << s.x;
    std::printf("  x %.3f y %.3f: %.3f x %.3f m in %.3f x %.3f m, z_c %.3f\n", s.x, s.y,
                s.robot_width, s.robot_height, s.free_width, s.free_height, s.spec.waist_height);
    if (std::abs(s.x - 4.0) < 0.3) {
      lowest_at_gate1 = std::min(lowest_at_gate1, s.robot_height);
      width_at_gate1 = std::max(width_at_gate1, s.robot_width);
    }
    if (std::abs(s.x - 7.0) < 0.3) narrowest_at_gate2 = std::min(narrowest_at_gate2, s.robot_width);
    if (s.x > 5.2 && s.x < 5.8) height_between = std::max(height_between, s.robot_height);
  }
  std::printf(
      "%zu steps; at gate 1 %.3f m high, %.3f m wide; at gate 2 %.3f m wide; between "
      "%.3f m high\n",
      steps.size(), lowest_at_gate1, width_at_gate1, narrowest_at_gate2, height_between);
  // Lower only as much as the first opening needs (1.2 m less the clearance, within one level),
  // not narrower there; up again between the gates; narrow at the second.
  EXPECT_LT(lowest_at_gate1, 1.2 - o.clearance_m);
  EXPECT_GT(lowest_at_gate1, 1.2 - o.clearance_m - 0.05);
  EXPECT_NEAR(width_at_gate1, planner_->level(0, 0).width, 0.02);
  EXPECT_NEAR(height_between, planner_->level(0, 0).height, 0.01);
  EXPECT_LT(narrowest_at_gate2, 0.8 - 2 * planner_->lateral_margin(planner_->level(0, 0)));
  // Smoothly: the waist changes over several steps, never by more than one step's share.
  for (std::size_t i = 1; i < steps.size(); ++i)
    EXPECT_LT(std::abs(steps[i].spec.waist_height - steps[i - 1].spec.waist_height), 0.09) << i;
}

// How far above the first board's top (1.2 m, at x 4.0 to 4.05) less the clearance the
// postures on the way through the steps reach, where their parts along the path overlap it:
// at each quarter of a step, the height level between the one it starts and the one it ends in
// (rounded toward the start). From the boards' geometry, not the planner's check.
double worst_on_the_way(const StepPlanner& planner, const std::vector<PlannedStep>& steps,
                        bool box = false) {
  const double c = planner.options().clearance_m;
  double worst = -1;
  for (std::size_t i = 1; i < steps.size(); ++i) {
    const PlannedStep& a = steps[i - 1];
    const PlannedStep& b = steps[i];
    for (const double u : {0.0, 0.25, 0.5, 0.75, 1.0}) {
      const double xu = a.x + u * (b.x - a.x);
      const int du = a.duck + static_cast<int>(std::trunc(u * (b.duck - a.duck)));
      const int nu = a.narrow + static_cast<int>(std::trunc(u * (b.narrow - a.narrow)));
      const PostureLevel& p = planner.level(du, nu);
      // Each part of the silhouette along the path that overlaps the board (the box without).
      std::vector<HeightSegment> parts = p.profile;
      if (parts.empty() || box) parts = {{p.back, p.front, p.height}};
      for (const HeightSegment& part : parts)
        if (xu + part.front + c > 4.0 && xu + part.back - c < 4.05)
          worst = std::max(worst, part.height + c - 1.2);
    }
  }
  return worst;
}

// The postures on the way through the steps (at each quarter, between the levels a step starts
// and ends in), against the first board: with box silhouettes over their whole length, the
// unchecked walk's are up to 0.034 m above its top less the clearance, and the walk with the
// transitions checked stays under it. Measured by their parts along the path (the profiles,
// profile_bin_m 0.04), the head is past the board before the posture on the way is too high
// there: both walks stay under it, and so does the walk planned with the profiles.
TEST_F(PlannerTest, PosturesOnTheWayDownStayUnderTheBoardWithTransitionsChecked) {
  const double goal = 10.5 - planner_->front() - planner_->options().safe_distance_m - 0.01;
  const FreeSpaceGrid g = grid_with(paper_boards());
  StepPlan last;
  const PlannerState start;
  const std::vector<PlannedStep> unchecked = walk(g, &last, goal, false, start);
  const double without = worst_on_the_way(*planner_, unchecked, true);
  const std::vector<PlannedStep> checked = walk(g, &last, goal, true, start);
  EXPECT_TRUE(last.goal_reached) << last.stop_reason;
  const double with = worst_on_the_way(*planner_, checked, true);
  const std::vector<PlannedStep> profiled = walk(g, &last, goal, false, start, 0.04);
  EXPECT_TRUE(last.goal_reached) << last.stop_reason;
  PlannerOptions po = planner_->options();
  po.profile_bin_m = 0.04;
  const StepPlanner by_parts(*generator_, po);
  const double profile = worst_on_the_way(by_parts, profiled);
  const double unchecked_by_parts = worst_on_the_way(by_parts, unchecked);
  std::printf(
      "postures on the way above the board's top less the clearance: boxes %.3f m unchecked "
      "(%.3f m by their parts), %.3f m checked (%zu and %zu steps); profiles %.3f m unchecked "
      "(%zu steps)\n",
      without, unchecked_by_parts, with, unchecked.size(), checked.size(), profile,
      profiled.size());
  EXPECT_GT(without, 0.0);  // the box mid-step, still higher, over the board (measured 0.034 m)
  EXPECT_LE(with, 1e-9);
  EXPECT_LE(unchecked_by_parts, 1e-9);  // -0.015 m
  EXPECT_LE(profile, 1e-9);
}

TEST_F(PlannerTest, StopsBeforeAGateTooSmall) {
  StepPlan last;
  const std::vector<PlannedStep> steps = walk(grid_with({{5.0, 0.05, 0.5, 1.0, 0.0}}), &last, 10.3);
  ASSERT_FALSE(steps.empty());
  EXPECT_TRUE(last.stop);
  EXPECT_NE(last.stop_reason.find("no posture passes at x = 5"), std::string::npos)
      << last.stop_reason;
  const double x_end = steps.back().x;
  std::printf("stopped at x %.3f m: %s\n", x_end, last.stop_reason.c_str());
  EXPECT_LE(x_end + planner_->front(), 5.0 - planner_->options().safe_distance_m + 0.02);
  EXPECT_GT(x_end + planner_->front(), 5.0 - planner_->options().safe_distance_m - 0.3);
}

// The number that follows `key` in `text` (NaN where the key is not there).
double number_after(const std::string& text, const std::string& key) {
  const std::size_t at = text.find(key);
  if (at == std::string::npos) return std::nan("");
  return std::stod(text.substr(at + key.size()));
}

// With PlannerOptions::observe_distance_m, the robot walks toward a gate too small and holds,
// stepping in place, that far before the nearest cell a posture there needs (where its view
// still covers the gate); released
// (PlannerState::observe false), it walks on and stops the safe distance before it.
TEST_F(PlannerTest, HoldsWhereItStillSeesTheBlockedPlaceThenWalksUpToIt) {
  const FreeSpaceGrid g = grid_with({{5.0, 0.05, 0.5, 1.0, 0.0}});
  PlannerOptions o = planner_->options();
  o.goal_x_m = 10.3;
  o.observe_distance_m = 1.95;
  const StepPlanner planner(*generator_, o);
  PlannerState s;
  StepPlan p;
  auto take = [&](const PlannedStep& ps) {
    (ps.spec.foot == Foot::kLeft ? s.left : s.right) = ps.spec.to;
    s.next_foot = ps.spec.foot == Foot::kLeft ? Foot::kRight : Foot::kLeft;
    s.duck = ps.duck;
    s.narrow = ps.narrow;
  };
  auto in_place = [&](const PlannedStep& ps) {
    const Eigen::Vector3d& at = ps.spec.foot == Foot::kLeft ? s.left : s.right;
    return (ps.spec.to - at).norm() < 1e-9;
  };
  for (int plans = 0; plans < 100; ++plans) {
    p = planner.plan(s, g);
    ASSERT_FALSE(p.steps.empty());
    if (p.stop || (p.hold && in_place(p.steps.front()))) break;
    take(p.steps.front());
  }
  ASSERT_TRUE(p.hold) << p.stop_reason;
  EXPECT_FALSE(p.stop);
  EXPECT_NEAR(p.path.block_x, 5.0, 0.02 + 1e-9);  // the board's first cells
  const double x_mid = 0.5 * (s.left.x() + s.right.x());
  std::printf("holds at x %.3f m (block at %.3f m), %zu steps in place\n", x_mid, p.path.block_x,
              p.steps.size());
  // The distance from the nearest cell a posture at block_x needs (its reach behind it).
  const double nearest = p.path.block_x + planner.back();
  EXPECT_LT(planner.back(), -0.2);
  EXPECT_LE(x_mid, nearest - o.observe_distance_m + o.goal_tolerance_m + 1e-9);
  EXPECT_GT(x_mid, nearest - o.observe_distance_m - o.step_length_m);
  EXPECT_EQ(static_cast<int>(p.steps.size()), o.max_in_place_steps);
  for (const PlannedStep& ps : p.steps) EXPECT_TRUE(in_place(ps));  // each sole where it stands
  s.observe = false;  // looking did not open the way
  for (int i = 0; i < 100; ++i) {
    p = planner.plan(s, g);
    ASSERT_FALSE(p.steps.empty());
    EXPECT_FALSE(p.hold);
    take(p.steps.front());
    if (p.stop && p.steps.size() == 1) break;
  }
  ASSERT_TRUE(p.stop);
  const double x_end = 0.5 * (s.left.x() + s.right.x());
  EXPECT_LE(x_end + planner.front(), 5.0 - o.safe_distance_m + 0.02);
  EXPECT_GT(x_end + planner.front(), 5.0 - o.safe_distance_m - 0.3);
}

// A gate 0.6 m wide and 1.6 m high: the stop names the place, what the posture that comes closest
// needs across (the least width and margins of every posture under the opening's top) and the
// widest run free there, and what the cells it needs are as the grid's evidence says.
TEST_F(PlannerTest, TheStopReasonNamesTheCriterionThatFailsWithItsNumbers) {
  const double top = 1.6;
  for (const CellEvidence why : {CellEvidence::kOccupied, CellEvidence::kHidden}) {
    FreeSpaceGrid g = grid_with({{5.0, 0.05, 0.6, top, 0.0}});
    g.evidence.resize(g.free.size());
    for (std::size_t i = 0; i < g.free.size(); ++i)
      g.evidence[i] = static_cast<std::uint8_t>(g.free[i] ? CellEvidence::kFree : why);
    StepPlan last;
    walk(g, &last, 10.3);
    ASSERT_TRUE(last.stop);
    const std::string& r = last.stop_reason;
    std::printf("%s\n", r.c_str());
    EXPECT_NE(r.find("no posture passes at x = 5"), std::string::npos) << r;
    double need = 1e9;
    const double c = planner_->options().clearance_m;
    for (int d = 0; d <= planner_->levels(); ++d)
      for (int n = 0; n <= planner_->levels(); ++n) {
        const PostureLevel& p = planner_->level(d, n);
        if (p.height + c <= top) need = std::min(need, p.width + 2 * planner_->lateral_margin(p));
      }
    EXPECT_NEAR(number_after(r, "needs "), need, 0.0005 + 1e-9) << r;
    // The opening's free cells are centred from -0.29 to 0.29 m: 0.6 m of the grid.
    EXPECT_NEAR(number_after(r, "the widest run free up to there is "), 0.6, 0.0005 + 1e-9) << r;
    const int blocked = static_cast<int>(number_after(r, "of the cells it needs there, "));
    EXPECT_GT(blocked, 0) << r;
    const int occupied = static_cast<int>(number_after(r, "are not free: "));
    const int hidden = static_cast<int>(number_after(r, "seen occupied, "));
    EXPECT_EQ(occupied, why == CellEvidence::kOccupied ? blocked : 0) << r;
    EXPECT_EQ(hidden, why == CellEvidence::kHidden ? blocked : 0) << r;
    EXPECT_EQ(r.find("has not seen that space free") != std::string::npos,
              why == CellEvidence::kHidden)
        << r;
  }
}

// A block 0.3 m deep from the map's right side leaves 0.9 m of room on its left (y 0.09 to
// 0.99 m); the strip of it beyond y = 0.6 m, from 4.7 m to 5.6 m, is never seen, so that the
// 0.51 m seen free is less than any posture needs and the way is blocked there. The look place
// is the mean of that strip's cells the posture lacks, on the side where they lie; the same
// strip seen occupied or hidden behind a surface gives none (looking changes nothing), and seen
// free the way is open. Mirrored across the path, the place mirrors.
TEST_F(PlannerTest, TheLookPlaceOfABlockedPlaceIsWhatItLacksNeverSeen) {
  for (const double side : {1.0, -1.0}) {
    for (const CellEvidence strip : {CellEvidence::kUnseen, CellEvidence::kOccupied,
                                     CellEvidence::kHidden, CellEvidence::kFree}) {
      FreeSpaceGrid g = grid_with({{5.0, 0.3, 0.9, 1.8, side * 0.54}});
      g.evidence.resize(g.free.size());
      for (int k = 0; k < g.size.z(); ++k)
        for (int j = 0; j < g.size.y(); ++j)
          for (int i = 0; i < g.size.x(); ++i) {
            const std::size_t c = static_cast<std::size_t>(i + g.size.x() * (j + g.size.y() * k));
            const Eigen::Vector3d p = g.origin + g.resolution * Eigen::Vector3d(i, j, k);
            const bool in_strip = side * p.y() > 0.6 && p.x() > 4.7 && p.x() < 5.6 && k > 0;
            if (in_strip) g.free[c] = strip == CellEvidence::kFree ? 1 : 0;
            g.evidence[c] = static_cast<std::uint8_t>(in_strip    ? strip
                                                      : g.free[c] ? CellEvidence::kFree
                                                                  : CellEvidence::kOccupied);
          }
      PlannerState s;
      s.left = Eigen::Vector3d(3.8, 0.095, 0);
      s.right = Eigen::Vector3d(3.8, -0.095, 0);
      const StepPlan p = planner_->plan(s, g);
      const std::optional<Eigen::Vector3d> look = planner_->block_look_place(g, p.path);
      SCOPED_TRACE(std::to_string(side) + " " + std::to_string(static_cast<int>(strip)));
      if (strip == CellEvidence::kFree) {
        EXPECT_FALSE(p.path.blocked);
        EXPECT_FALSE(look.has_value());
        continue;
      }
      ASSERT_TRUE(p.path.blocked);
      EXPECT_NEAR(p.path.block_x, 5.0, 0.25);
      if (strip != CellEvidence::kUnseen) {
        EXPECT_FALSE(look.has_value());
        continue;
      }
      ASSERT_TRUE(look.has_value());
      std::printf("blocked at %.3f: look at %.3f, %.3f, %.3f\n", p.path.block_x, look->x(),
                  look->y(), look->z());
      // The strip's cells from the run's edge (0.6 m) out to the map's side (0.99 m), nearer
      // than the posture's need past the edge: their mean lies across the strip, at the
      // block's place along the path, in the heights the posture needs.
      EXPECT_GT(side * look->y(), 0.61);
      EXPECT_LT(side * look->y(), 0.99);
      EXPECT_NEAR(side * look->y(), 0.5 * (0.61 + 0.99), 0.06);
      EXPECT_GT(look->x(), 4.7);
      EXPECT_LT(look->x(), 5.6);
      EXPECT_GT(look->z(), 0.5);
      EXPECT_LT(look->z(), 1.0);
    }
  }
}

// The robot stands in a passage 1 m long whose free run (0.62 m) is 3 mm narrower than what
// its narrowest posture needs with the clearance and sway (its soles landed off the plan, the
// map's edges came nearer): with PlannerOptions::recovery_clearance_m it plans with the
// clearance it has there, 5 mm less, and walks out; without, it stops where it stands.
TEST_F(PlannerTest, WalksOutOfAPlaceTighterThanTheClearance) {
  // Free cells centred from -0.29 to 0.31 m: the run from -0.3 to 0.32 m.
  const FreeSpaceGrid g = grid_with({{4.5, 1.0, 0.63, 1.7, 0.01}});
  const double right = -0.30, left = 0.32;
  PlannerOptions o = planner_->options();
  o.goal_x_m = 7.0;
  int d0 = 0, n0 = 0;
  double need = 1e9;
  for (int d = 0; d <= planner_->levels(); ++d)
    for (int n = 0; n <= planner_->levels(); ++n) {
      const PostureLevel& p = planner_->level(d, n);
      const double w = p.width + 2 * planner_->lateral_margin(p);
      if (w < need) std::tie(need, d0, n0) = std::make_tuple(w, d, n);
    }
  ASSERT_GT(need, left - right);
  ASSERT_LT(need - 0.01, left - right);
  const PostureLevel& p0 = planner_->level(d0, n0);
  const double y0 = 0.5 * (left + right) - 0.5 * (p0.left + p0.right);  // centred
  for (const double recovery : {0.0, 0.01}) {
    o.recovery_clearance_m = recovery;
    const StepPlanner planner(*generator_, o);
    PlannerState s;
    s.left = Eigen::Vector3d(5.0, y0 + 0.5 * o.foot_spacing_m, 0);
    s.right = Eigen::Vector3d(4.85, y0 - 0.5 * o.foot_spacing_m, 0);  // a step behind
    s.next_foot = Foot::kRight;
    s.duck = d0;
    s.narrow = n0;
    StepPlan p;
    double worst = 1e9;  // the least room kept to either side in the passage, with the sway
    for (int i = 0; i < 100; ++i) {
      p = planner.plan(s, g);
      if (p.steps.empty() || p.stop || p.goal_reached) break;
      const PlannedStep& ps = p.steps.front();
      (ps.spec.foot == Foot::kLeft ? s.left : s.right) = ps.spec.to;
      s.next_foot = ps.spec.foot == Foot::kLeft ? Foot::kRight : Foot::kLeft;
      s.duck = ps.duck;
      s.narrow = ps.narrow;
      const PostureLevel& l = planner.level(ps.duck, ps.narrow);
      const double sway = planner.lateral_margin(l) - o.clearance_m;
      if (ps.x + l.back < 5.5)
        worst = std::min({worst, left - (ps.y + l.left + sway), ps.y + l.right - sway - right});
    }
    std::printf("recovery %.3f m: %s, the least room to a side %.4f m; %s\n", recovery,
                p.goal_reached ? "goal" : "stopped", worst, p.stop_reason.c_str());
    if (recovery == 0) {
      EXPECT_TRUE(p.stop);
      EXPECT_FALSE(p.goal_reached);
      // Where nothing fits, not even the soles brought side by side: no step at all (the sole
      // behind stays behind).
      EXPECT_TRUE(p.steps.empty()) << p.steps.size() << " steps";
    } else {
      EXPECT_TRUE(p.goal_reached) << p.stop_reason;
      EXPECT_GE(worst, o.clearance_m - recovery - 1e-9);
      EXPECT_LT(worst, o.clearance_m);
    }
  }
}

TEST_F(PlannerTest, SteersToAnOffsetOpening) {
  StepPlan last;
  const std::vector<PlannedStep> steps = walk(grid_with({{5.0, 0.05, 1.0, 1.6, 0.35}}), &last, 7.0);
  EXPECT_TRUE(last.goal_reached) << last.stop_reason;
  for (const PlannedStep& s : steps) {
    if (std::abs(s.x - 5.0) < 0.2) {
      // Steered towards the opening (1.0 m wide about y = 0.35) and inside it with its width,
      // the clearance and the sway (a narrower posture where it is off the middle).
      // The opening's free cells are centred from -0.13 to 0.83 m: its edges at -0.14 and
      // 0.84 m on the grid.
      const PostureLevel& p = planner_->level(s.duck, s.narrow);
      const double margin = planner_->lateral_margin(p, 0.5 * planner_->min_spacing());
      EXPECT_GT(s.y, 0.15) << "x " << s.x;  // 0.19 - 0.24 m
      EXPECT_GE(s.y + p.right - margin, -0.14 - 1e-9) << "x " << s.x;
      EXPECT_LE(s.y + p.left + margin, 0.84 + 1e-9) << "x " << s.x;
    }
  }
}

// Standing 0.45 m before a board whose opening's middle is 0.35 m to the right: every place on
// the lateral path fits, and so must the way between them (a step sweeps the box between where
// it starts and ends). The path used to turn toward the opening from where the robot stood, its
// stations each inside the free space but the way to the first one through the board's edge:
// the robot stepped in place, and the closed loop stalled in front of the second board of a
// zigzag. Now it sidesteps first and walks straight through.
TEST_F(PlannerTest, SidestepsFirstWhereTheWayIntoAnOpeningRightAheadCutsItsEdge) {
  const Board board{5.0, 0.05, 1.0, 1.6, -0.35};
  const FreeSpaceGrid g = grid_with({board});
  PlannerState start;
  start.left = Eigen::Vector3d(4.55, 0.095, 0);
  start.right = Eigen::Vector3d(4.55, -0.095, 0);
  StepPlan last;
  const std::vector<PlannedStep> steps = walk(g, &last, 6.5, false, start);
  EXPECT_TRUE(last.goal_reached) << last.stop_reason;
  // The first plan's path: where it goes across between consecutive stations, the posture of
  // the second stands over the box they span (its columns checked on the grid itself, not
  // through the planner's profile; straight on, each station's posture over its own slices).
  const StepPlan first = planner_->plan(start, g);
  const std::vector<PathStation>& st = first.path.stations;
  ASSERT_GE(st.size(), 4u);
  const SpaceQuery q;
  const double clearance = planner_->options().clearance_m;
  int across = 0;
  for (std::size_t k = 1; k < st.size(); ++k) {
    if (std::abs(st[k].y - st[k - 1].y) < 1e-9) continue;
    ++across;
    const PostureLevel& p = planner_->level(st[k].fit.duck, st[k].fit.narrow);
    const double margin = planner_->lateral_margin(p, 0.5 * planner_->options().foot_spacing_m);
    const double y_lo = std::min(st[k - 1].y, st[k].y) + p.right - margin;
    const double y_hi = std::max(st[k - 1].y, st[k].y) + p.left + margin;
    const double x_lo = std::min(st[k - 1].x, st[k].x) + p.back - clearance;
    const double x_hi = std::max(st[k - 1].x, st[k].x) + p.front + clearance;
    for (double x = x_lo; x <= x_hi; x += 0.02)
      EXPECT_GE(free_height(g, q, x, 0.5 * (y_lo + y_hi), y_hi - y_lo - 0.04),
                p.height + clearance - 0.02)
          << "stations " << k - 1 << " - " << k << " at x " << x;
  }
  EXPECT_GE(across, 3);
  // It sidesteps where it stands before it advances (the second station at the first's x)...
  EXPECT_NEAR(st[1].x, st[0].x, 1e-9);
  EXPECT_LT(st[1].y, -0.15);
  // ... and every step walked through the board is inside the opening (-0.85 to 0.15 m; its
  // free cells' edges at -0.84 and 0.14 m on the grid) with its margins.
  int through = 0;
  for (const PlannedStep& s : steps) {
    const PostureLevel& p = planner_->level(s.duck, s.narrow);
    if (s.x + p.front < board.x || s.x + p.back > board.x + board.thickness) continue;
    ++through;
    EXPECT_GE(s.y + p.right - planner_->options().clearance_m, -0.84 - 1e-9) << "x " << s.x;
    EXPECT_LE(s.y + p.left + planner_->options().clearance_m, 0.14 + 1e-9) << "x " << s.x;
  }
  EXPECT_GE(through, 2);
}

// Solid boxes (min x, y, z; max x, y, z) on the paper's map (as grid_with), the floor's row not
// free.
struct Solid {
  double x0, y0, z0, x1, y1, z1;
};
FreeSpaceGrid grid_of(const std::vector<Solid>& solids) {
  FreeSpaceGrid g = grid_with({});
  for (int k = 0; k < g.size.z(); ++k)
    for (int j = 0; j < g.size.y(); ++j)
      for (int i = 0; i < g.size.x(); ++i) {
        const Eigen::Vector3d p = g.origin + g.resolution * Eigen::Vector3d(i, j, k);
        for (const Solid& b : solids)
          if (p.x() > b.x0 && p.x() < b.x1 && p.y() > b.y0 && p.y() < b.y1 && p.z() > b.z0 &&
              p.z() < b.z1)
            g.free[static_cast<std::size_t>(i + g.size.x() * (j + g.size.y() * k))] = 0;
      }
  return g;
}

// A corridor 0.64 m wide starting 0.2 m ahead of a robot standing ducked 10 levels: half a step
// on only a high narrow posture stands in it, and a step rises at most relax_levels. The reason
// names the levels that stand there (narrower than the corridor with its margins, as their widths
// give it) and that none of the levels a step reaches does (each wider than that, a second way).
TEST_F(PlannerTest, AStepThatCannotAdvanceSaysWhatFailsThere) {
  const double half = 0.32;
  const FreeSpaceGrid g = grid_of({{4.75, -2, 0, 6.0, -half, 2}, {4.75, half, 0, 6.0, 2, 2}});
  const SliceProfile profile(g, planner_->options().space, 3.6, 6.5);
  const std::string why =
      planner_->advance_reason(profile, g, 4.55, 0.0, 10, 0, 0.095, 4.67, 0.0, 0.0, 10);
  std::printf("%s\n", why.c_str());
  EXPECT_EQ(why.rfind("no step advances from x = 4.55 m, y 0 m (levels 10/0): half a step on, at "
                      "x = 4.67 m (the path at y 0 m, a step reaching y 0 m), levels ",
                      0),
            0u)
      << why;
  EXPECT_NE(why.find("and a step rises at most 2 levels from the 10 the way ahead asks for: none "
                     "of duck levels 8 to 20 stands there"),
            std::string::npos)
      << why;
  const std::size_t at = why.find("), levels ") + 10;
  const int a = std::stoi(why.substr(at)), b = std::stoi(why.substr(why.find('/', at) + 1));
  // The corridor's free cells (centres inside it, 0.02 m apart) reach its walls: 0.64 m.
  const double room = 2 * half;
  auto need = [&](int d, int n) {
    const PostureLevel& p = planner_->level(d, n);
    return p.width + 2 * planner_->lateral_margin(p, 0.095);
  };
  EXPECT_LE(need(a, b), room + 1e-9) << a << "/" << b;
  EXPECT_LT(a, 8);
  for (int d = 8; d <= planner_->levels(); ++d)
    for (int n = 0; n <= planner_->levels(); ++n) EXPECT_GT(need(d, n), room) << d << "/" << n;
  // Where no posture stands at all (the corridor 0.5 m wide), the one that comes closest, with
  // what it needs and what there is.
  const FreeSpaceGrid narrow = grid_of({{4.75, -2, 0, 6.0, -0.25, 2}, {4.75, 0.25, 0, 6.0, 2, 2}});
  const SliceProfile narrow_profile(narrow, planner_->options().space, 3.6, 6.5);
  const std::string closest =
      planner_->advance_reason(narrow_profile, narrow, 4.55, 0.0, 0, 0, 0.095, 4.67, 0.0, 0.0, 0);
  std::printf("%s\n", closest.c_str());
  EXPECT_NE(closest.find("the posture that comes closest (levels "), std::string::npos) << closest;
  // The free cells' centres within 0.25 m of the middle, and their half cells: 0.52 m, short of
  // the 0.623 m the narrowest needs with its margins.
  EXPECT_NE(closest.find("the widest run free up to there is 0.52 m"), std::string::npos)
      << closest;
  EXPECT_NEAR(need(3, 20), 0.623, 0.001);
}

// The lead (StepPlanner::set_lead): the lateral path keeps to a route's y instead of the goal's
// line. Its y: where the route first passes each x, linear between, its first y before it and
// the goal's line past it; a route turning back along x is read where it first got there. In
// the open, with the goal's line at y 0, the path toward a route 0.5 m left from x 4.5 m on goes
// over to it (the turns it takes cost more than the distance from it: on the way, 0.2 m or more
// over 1.4 m on), where without the lead it stays on the goal's line; and before a block on the
// goal's line, its room 0.9 m left, the led path is further over toward the room.
TEST_F(PlannerTest, TheLateralPathLeadsAlongTheRouteInsteadOfTheGoalsLine) {
  StepPlanner planner(*generator_, planner_->options());
  planner.set_goal(9.0, 0.0);
  EXPECT_EQ(planner.lead_y(5.0), 0.0);
  planner.set_lead({{3.6, 0.0}, {4.0, 0.2}, {3.8, 0.9}, {4.5, 0.5}, {9.0, 0.5}});
  EXPECT_DOUBLE_EQ(planner.lead_y(3.0), 0.0);
  EXPECT_NEAR(planner.lead_y(3.8), 0.1, 1e-12);  // (3.8, 0.9) came after x 4.0: left out
  EXPECT_NEAR(planner.lead_y(4.25), 0.35, 1e-12);
  EXPECT_DOUBLE_EQ(planner.lead_y(6.0), 0.5);
  EXPECT_DOUBLE_EQ(planner.lead_y(9.5), 0.0);  // past the route: the goal's line
  EXPECT_THROW(planner.set_lead({{4.0, std::nan("")}}), InputError);

  const FreeSpaceGrid open = grid_of({});
  const SliceProfile profile(open, planner.options().space, 3.6, 7.0);
  const LateralPath led = planner.lateral_path(profile, 3.6, 0.0, 6.5);
  planner.set_lead({});
  const LateralPath plain = planner.lateral_path(profile, 3.6, 0.0, 6.5);
  std::printf("the path at x 5 and 6.5 m: %.3f and %.3f m led, %.3f and %.3f m on the goal's "
              "line\n",
              led.y_at(5.0), led.y_at(6.5), plain.y_at(5.0), plain.y_at(6.5));
  EXPECT_GT(led.y_at(5.0), 0.2);  // on its way there (the turns cost more than the distance)
  EXPECT_GT(led.y_at(6.5), led.y_at(5.0));
  EXPECT_LE(led.y_at(6.5), 0.5 + 0.021);
  EXPECT_NEAR(plain.y_at(5.0), 0.0, 0.021);
  EXPECT_NEAR(plain.y_at(6.5), 0.0, 0.021);

  // The block 0.3 m deep across y -0.99 to 0.1 m at x 5.5 m (the grid's right side to 0.1 m).
  const FreeSpaceGrid block = grid_of({{5.5, -2, 0, 5.8, 0.1, 2}});
  const SliceProfile block_profile(block, planner.options().space, 3.6, 7.0);
  planner.set_lead({{3.6, 0.0}, {4.6, 0.45}, {9.0, 0.45}});
  const LateralPath around = planner.lateral_path(block_profile, 3.6, 0.0, 6.5);
  EXPECT_FALSE(around.blocked);
  const int L = planner.levels();
  EXPECT_GT(around.y_at(5.65), 0.1 + 0.5 * planner.level(0, L).width);
  // Before the block, at x 4.5 m, the led path is 0.05 m or more further over than the plain one.
  planner.set_lead({});
  const LateralPath straight = planner.lateral_path(block_profile, 3.6, 0.0, 6.5);
  std::printf("beside the block at x 4.5 m: %.3f m led, %.3f m on the goal's line\n",
              around.y_at(4.5), straight.y_at(4.5));
  EXPECT_GT(around.y_at(4.5), straight.y_at(4.5) + 0.05);
}

// The profiles along the path (PlannerOptions::profile_bin_m): the lowest posture, bent forward,
// stands with its low back under a shelf 0.6 m up that ends just behind its higher parts; its
// box (1.1 m high over its whole length) does not. Checked on the grid itself (free_height over
// each part's slices, not the planner's envelopes); moved 0.1 m back, a higher part is under the
// shelf and it does not stand.
TEST_F(PlannerTest, TheProfileAlongThePathLetsALowBackStandUnderAShelf) {
  PlannerOptions o = planner_->options();
  o.profile_bin_m = 0.04;
  const StepPlanner profiled(*generator_, o);
  const int L = profiled.levels();
  const PostureLevel& p = profiled.level(L, 0);
  const double c = o.clearance_m, x_end = 5.0, shelf = 0.6;
  const FreeSpaceGrid g = grid_of({{3.5, -2, shelf, x_end, 2, 2}});
  // The back parts low enough for the shelf, and the first that is not.
  std::size_t k = 0;
  while (k < p.profile.size() && p.profile[k].height + c <= shelf - 0.02) ++k;
  ASSERT_GT(k, 0u);
  ASSERT_LT(k, p.profile.size());
  std::printf("parts under the shelf: %zu of %zu, from %.3f to %.3f m (%.3f m high at most)\n", k,
              p.profile.size(), p.back, p.profile[k - 1].front, p.profile[k - 1].height);
  const double x = x_end + c - p.profile[k].back + 0.03;  // part k 1.5 cells past the shelf
  const SpaceQuery q;
  // On the grid: every part under the free height over its slices, with the clearance.
  auto stands_on_grid = [&](double at) {
    bool ok = true;
    for (const HeightSegment& part : p.profile)
      for (double xs = at + part.back - c; xs <= at + part.front + c + 1e-9; xs += 0.01)
        ok = ok &&
             free_height(g, q, xs, 0.5 * (p.left + p.right), p.width + 2 * c) >= part.height + c;
    return ok;
  };
  EXPECT_TRUE(stands_on_grid(x));
  EXPECT_TRUE(profiled.fits(SliceProfile(g, q, 3.6, 7.0), x, 0.0, L, 0));
  EXPECT_FALSE(planner_->fits(SliceProfile(g, q, 3.6, 7.0), x, 0.0, L, 0));  // boxes
  EXPECT_FALSE(stands_on_grid(x - 0.1));
  EXPECT_FALSE(profiled.fits(SliceProfile(g, q, 3.6, 7.0), x - 0.1, 0.0, L, 0));
  // The room it reports: the posture's height plus the smallest headroom over its parts, as
  // the grid has it (within a cell).
  const PostureFit f = profiled.fit(SliceProfile(g, q, 3.6, 7.0), x, 0.0, L, 0);
  ASSERT_TRUE(f.fits);
  EXPECT_EQ(f.duck, L);
  EXPECT_EQ(f.narrow, 0);
  double headroom = 9;
  for (const HeightSegment& part : p.profile)
    for (double xs = x + part.back - c; xs <= x + part.front + c + 1e-9; xs += 0.01)
      headroom = std::min(
          headroom, free_height(g, q, xs, 0.5 * (p.left + p.right), p.width + 2 * c) - part.height);
  std::printf("free height %.3f m, the posture %.3f m, headroom on the grid %.3f m\n",
              f.free_height, p.height, headroom);
  EXPECT_NEAR(f.free_height, p.height + headroom, 0.02);
  EXPECT_LT(f.free_height, 1.7);  // not the open room's top: the back's headroom under the shelf
}

// The choice of the next step's levels (paper IV-B: the smallest rate of waist height change
// that fits the space ahead, then the width the same way), checked against the rates worked out
// here from the places ahead.
TEST_F(PlannerTest, StepLevelsTakeTheSmallestRateOfChangeThatFitsAhead) {
  const StepPlanner& P = *planner_;
  const PlannerOptions& o = P.options();
  const int L = P.levels();
  // Places every 2 cm from 5.02 to 6.0 m, free height `h(x)`, the posture fitting there (d, n).
  auto places = [&](auto h, int d, int n) {
    std::vector<PathStation> st;
    for (int i = 1; i <= 49; ++i) {
      PathStation p;
      p.x = 5.0 + 0.02 * i;
      p.fit.fits = true;
      p.fit.duck = d;
      p.fit.narrow = n;
      p.fit.free_height = h(p.x);
      st.push_back(p);
    }
    return st;
  };
  const double X = 5.0, support_x = 5.0, x_reach = 6.0;
  // Down: a board's 1.2 m from 5.8 m on. The rate: the largest (h_now - (free - clearance)) /
  // distance over the places.
  {
    const std::vector<PathStation> st = places([](double x) { return x >= 5.8 ? 1.2 : 1.7; }, 0, 0);
    const StepLevels s = P.step_levels(st, X, 0, 0, support_x, 1e9, x_reach);
    const double h0 = P.level(0, 0).height;
    double rate = 0;
    for (const PathStation& p : st)
      rate = std::max(rate, (h0 - (p.fit.free_height - o.clearance_m)) / (p.x - X));
    const double h_max = h0 - rate * (s.x_next - X);
    std::printf("down: rate %.4f, step to %.4f m, level %d (%.4f m <= %.4f m)\n", rate, s.x_next,
                s.duck, P.level(s.duck, 0).height, h_max);
    EXPECT_NEAR(rate, (h0 - 1.16) / 0.8, 1e-9);  // the board's first place decides
    EXPECT_LE(P.level(s.duck, s.narrow).height, h_max + 1e-9);
    ASSERT_GT(s.duck, 0);
    EXPECT_GT(P.level(s.duck - 1, s.narrow).height, h_max);  // the highest that does
    EXPECT_GE(s.x_next, support_x + 0.5 * o.low_step_length_m - 1e-9);
    EXPECT_LE(s.x_next, support_x + 0.5 * o.step_length_m + 1e-9);
    EXPECT_EQ(s.narrow, 0);  // nothing narrower needed ahead
  }
  // Up, ducked at level 15 with everything free ahead: no faster than rise_rate a metre.
  {
    const std::vector<PathStation> st = places([](double) { return 1.7; }, 0, 0);
    const StepLevels s = P.step_levels(st, X, 15, 0, support_x, 1e9, x_reach);
    const double h_max = P.level(15, 0).height + o.rise_rate * (s.x_next - X);
    EXPECT_LT(s.duck, 15);
    EXPECT_LE(P.level(s.duck, 0).height, h_max + 1e-9);
    if (s.duck > 0) {
      EXPECT_GT(P.level(s.duck - 1, 0).height, h_max);
    }
  }
  // Up, but the space ahead holds it under 1.4 m less the clearance.
  {
    const std::vector<PathStation> st = places([](double) { return 1.4; }, 10, 0);
    const StepLevels s = P.step_levels(st, X, 15, 0, support_x, 1e9, x_reach);
    const double h_max =
        std::min(P.level(15, 0).height + o.rise_rate * (s.x_next - X), 1.4 - o.clearance_m);
    EXPECT_LE(P.level(s.duck, 0).height, h_max + 1e-9);
    if (s.duck > 0) {
      EXPECT_GT(P.level(s.duck - 1, 0).height, h_max);
    }
  }
  // Narrower: the posture fitting 0.6 m on is the narrowest; the width goes down at the
  // smallest rate that reaches it there.
  {
    const std::vector<PathStation> st = places([](double) { return 1.7; }, 0, 0);
    std::vector<PathStation> narrow = st;
    for (PathStation& p : narrow)
      if (p.x >= 5.6) p.fit.narrow = L;
    const StepLevels s = P.step_levels(narrow, X, 0, 0, support_x, 1e9, x_reach);
    const double w0 = P.level(0, 0).width, wn = P.level(0, L).width;
    const double w_max = w0 - (w0 - wn) / 0.6 * (s.x_next - X);
    std::printf("narrower: step to %.4f m, width level %d (%.4f m <= %.4f m)\n", s.x_next, s.narrow,
                P.level(s.duck, s.narrow).width, w_max);
    EXPECT_EQ(s.duck, 0);
    EXPECT_GT(s.narrow, 0);
    EXPECT_LE(P.level(0, s.narrow).width, w_max + 1e-9);
    EXPECT_GT(P.level(0, s.narrow - 1).width, w_max);  // the least narrowed that is
  }
  // A step never goes past x_max (the goal's x, or short of a stop).
  {
    const std::vector<PathStation> st = places([](double) { return 1.7; }, 0, 0);
    EXPECT_NEAR(P.step_levels(st, X, 0, 0, support_x, 5.05, x_reach).x_next, 5.05, 1e-12);
  }
}

// A robot whose collision mesh cannot be found: its silhouettes would miss a part, so the planner
// refuses it, naming the link and the file.
TEST(PlannerOptionsTest, ARobotWithAMissingMeshIsRefused) {
  std::ifstream in(default_robot_path());
  std::stringstream ss;
  ss << in.rdbuf();
  std::string urdf = ss.str();
  // The chest's collision box (its visual one comes first).
  const std::string box = "<geometry><box size=\"0.2400 0.3600 0.3600\"/></geometry></collision>";
  const auto at = urdf.find(box);
  ASSERT_NE(at, std::string::npos);
  urdf.replace(at, box.size(),
               "<geometry><mesh filename=\"meshes/chest.stl\"/></geometry></collision>");
  RobotModel model = RobotModel::from_string(urdf, "/tmp/gridwalk_no_such_dir/robot.urdf");
  PatternGenerator g(model);
  try {
    const StepPlanner p(g);
    FAIL() << "accepted";
  } catch (const InputError& e) {
    const std::string w = e.what();
    EXPECT_NE(w.find("collision geometry the planner needs cannot be read"), std::string::npos)
        << w;
    EXPECT_NE(w.find("meshes/chest.stl (not found: /tmp/gridwalk_no_such_dir/meshes/chest.stl)"),
              std::string::npos)
        << w;
  }
}

TEST(PlannerOptionsTest, BadOptionsAreNamed) {
  PlannerOptions o;
  o.planning_length_m = 0;
  o.levels = 0;
  try {
    o.validate();
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("planning-length"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("levels"), std::string::npos);
  }
  PlannerOptions r;
  r.recovery_clearance_m = -0.01;
  try {
    r.validate();
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("recovery-clearance = -0.01"), std::string::npos)
        << e.what();
  }
  r.recovery_clearance_m = 0.05;  // more than the clearance: it relieves no more than all of it
  EXPECT_NO_THROW(r.validate());
}

}  // namespace
}  // namespace gridwalk::loco

namespace gridwalk::loco {
namespace {

// Online: replanning at every step (one step ahead of the walk) and continuing the pattern gives
// the pattern the same steps planned at once would (the preview window only sees steps already
// known at each replanning).
TEST_F(PlannerTest, ReplanningEveryStepMatchesTheStepsPlannedAtOnce) {
  const FreeSpaceGrid g = grid_with({});
  WalkPlan start;
  start.stand_after_s = 0;
  Pattern online = generator_->generate(start);
  PlannerState s;
  double T = start.stand_before_s;
  std::vector<StepSpec> taken;
  for (int i = 0; i < 12; ++i) {
    // The first steps are known from the start (the standing before them is one preview).
    const std::size_t k = i == 0 ? 0 : static_cast<std::size_t>(std::lround(T / online.dt));
    const PatternSample& at = online.samples[k];
    s.left = Eigen::Vector3d(at.X_WLsole.translation().x(), at.X_WLsole.translation().y(), 0);
    s.right = Eigen::Vector3d(at.X_WRsole.translation().x(), at.X_WRsole.translation().y(), 0);
    const StepPlan p = planner_->plan(s, g);
    ASSERT_FALSE(p.steps.empty());
    WalkPlan rest;
    rest.stand_before_s = i == 0 ? start.stand_before_s : 0;
    for (const PlannedStep& ps : p.steps) rest.steps.push_back(ps.spec);
    const Continuation from{&online, k};
    splice(&online, generator_->generate(rest, &from));
    taken.push_back(p.steps.front().spec);
    s.next_foot = taken.back().foot == Foot::kLeft ? Foot::kRight : Foot::kLeft;
    T += taken.back().double_support_s + taken.back().single_support_s;
  }
  // Up to where the preview (1.6 s) of the online pattern starts to see steps the one planned at
  // once does not have (it stops after the taken steps).
  WalkPlan once = start;
  once.steps = taken;
  once.stand_after_s = 2.0;
  const Pattern at_once = generator_->generate(once);
  const std::size_t K = static_cast<std::size_t>(std::lround((T - 1.6) / online.dt));
  double dq = 0, dc = 0;
  for (std::size_t k = 0; k < K; ++k) {
    dq = std::max(
        dq, (online.samples[k].posture.q - at_once.samples[k].posture.q).cwiseAbs().maxCoeff());
    dc = std::max(dc, (online.samples[k].com_plan.x - at_once.samples[k].com_plan.x).norm() +
                          (online.samples[k].com_plan.y - at_once.samples[k].com_plan.y).norm());
  }
  std::printf("online vs at once over %.1f s: q %.2e rad, CoM %.2e m\n", K * online.dt, dq, dc);
  EXPECT_LT(dq, 1e-6);
  EXPECT_LT(dc, 1e-6);
}

}  // namespace
}  // namespace gridwalk::loco
