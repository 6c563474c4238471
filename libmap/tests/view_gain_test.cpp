#include "gridwalk/map/view_gain.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "gridwalk/core/error.hpp"

namespace gridwalk::map {
namespace {

// A camera at `position` looking along world +x (x right = -y, y down = -z).
Eigen::Isometry3d looking_forward(const Eigen::Vector3d& position) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  X.translation() = position;
  return X;
}

// 0.197 rad either side across (fx 400 px over 80 px: tan 0.2), 0.54 rad up and down (fy 100 px
// over 60 px): the view covers the heights 0.1 to 1.5 m from 1.7 m on.
constexpr double kFx = 400;

// One view from (0, 0, 0.8) along +x of a wall facing it at 3.5 m. With `wall`, also a wall
// along the path 0.25 m to the left: seen at a grazing angle in that view (its cells there are
// no surface within the tolerance, and the space beyond it is hidden), and face on from
// (2.5, -1.49, 0.8), looking along +y, over x = 2.15 to 2.85 m: there its cells are occupied.
// With rows_without_range, the rays of the image's top rows that many have no range: 35 rows,
// those rising steeper than 0.25, so that from 1.7 m on the space is seen free up to 0.8 + 0.25 d
// m (1.225 m at 1.7 m, 1.5 m from 2.8 m on), unseen above.
DenseGridMap one_view(bool wall, int rows_without_range = 0) {
  MapOptions mo;
  mo.band_near_m = 1.7;
  mo.band_far_m = 4.0;
  DenseGridMap map(GridSpec::from_bounds({0, -1.5, 0}, {5, 1.5, 1.6}, 0.02), mo);
  DepthFrame f;
  f.camera = PinholeCamera{kFx, 100, 79.5, 59.5, 160, 120};
  f.depth_m = cv::Mat1f(120, 160, 3.5f);
  f.depth_m.rowRange(0, rows_without_range).setTo(std::numeric_limits<float>::quiet_NaN());
  if (wall) {
    for (int v = 0; v < 120; ++v) {
      for (int u = 0; u < 160; ++u) {
        const double xc = (u - 79.5) / kFx;  // camera x is world -y
        if (xc < 0) f.depth_m(v, u) = static_cast<float>(std::min(3.5, 0.25 / -xc));
      }
    }
  }
  f.X_WC = looking_forward({0, 0, 0.8});
  map.integrate(f);
  if (wall) {
    DepthFrame side = f;
    side.depth_m = cv::Mat1f(120, 160, static_cast<float>(0.25 + 1.49));
    side.X_WC.linear() << 1, 0, 0, 0, 0, 1, 0, -1, 0;  // x right = +x, y down = -z, z = +y
    side.X_WC.translation() = Eigen::Vector3d(2.5, -1.49, 0.8);
    map.integrate(side);
  }
  return map;
}

GazeQuery query(const Eigen::Vector2d& goal) {
  GazeQuery q;
  q.camera = Eigen::Vector3d(0, 0, 0.8);
  q.heading_rad = 0;
  q.start = Eigen::Vector2d(0.3, 0);
  q.goal = goal;
  q.band_near_m = 1.7;
  q.band_far_m = 4.0;
  q.max_rad = 0.4;
  return q;
}

// Seen free: the wedge 2 x 0.2 d wide from 1.7 m to the wall at 3.5 m (0.7 m either side there).
bool in_wedge(const Eigen::Vector2d& p) { return p.x() > 1.7 && std::abs(p.y()) < 0.2 * p.x(); }

TEST(GazeTest, LooksAtTheFirstUnseenPlaceOnTheRouteAroundAWall) {
  const DenseGridMap map = one_view(false);
  for (const double side : {1.0, -1.0}) {
    const GazeChoice g = choose_gaze(map, query({4.5, side}));
    ASSERT_FALSE(g.route.empty());
    EXPECT_NEAR(g.route.front().x(), 0.3, 0.011);
    EXPECT_NEAR(g.route.back().y(), side, 0.011);
    // Around the wall's end, half the width (0.3 m) clear of it.
    for (const Eigen::Vector2d& p : g.route) {
      if (std::abs(p.x() - 3.5) < 0.03) {
        EXPECT_GT(side * p.y(), 0.7 + 0.3 - 0.03) << p.transpose();
      }
    }
    // The target: on the route, in the band, not seen (nearer than 1.7 m along the view, or
    // outside the wedge): where the route leaves the wedge's 0.34 to 0.4 m either side of the
    // path, as its grid moves have it (diagonal and straight in some order); the head turns
    // toward it, this side.
    ASSERT_TRUE(g.has_target);
    EXPECT_GE(g.target.norm(), 1.7);
    EXPECT_LT(g.target.norm(), 2.1);
    EXPECT_FALSE(in_wedge(g.target));
    EXPECT_NEAR(g.yaw_rad, std::atan2(g.target.y(), g.target.x()), 1e-12);
    EXPECT_GT(side * g.yaw_rad, 0.1);
    // Capped; and a turn smaller than min_turn_rad is not made.
    GazeQuery capped = query({4.5, side});
    capped.max_rad = 0.1;
    EXPECT_EQ(choose_gaze(map, capped).yaw_rad, side * 0.1);
    capped.max_rad = 0.4;
    capped.min_turn_rad = 0.5;
    EXPECT_EQ(choose_gaze(map, capped).yaw_rad, 0.0);
  }
  // A goal straight ahead inside the wedge: the route in the band is all seen free.
  const GazeChoice ahead = choose_gaze(map, query({3.0, 0.0}));
  ASSERT_FALSE(ahead.route.empty());
  EXPECT_FALSE(ahead.has_target);
  EXPECT_EQ(ahead.yaw_rad, 0.0);
  // Off: the head does not turn; the route and the target are the same.
  GazeQuery off = query({4.5, 1.0});
  off.max_rad = 0;
  const GazeChoice still = choose_gaze(map, off), turning = choose_gaze(map, query({4.5, 1.0}));
  EXPECT_EQ(still.yaw_rad, 0.0);
  EXPECT_EQ(still.route, turning.route);
  EXPECT_TRUE(still.has_target);
  EXPECT_EQ(still.target, turning.target);
}

TEST(GazeTest, TheRouteKeepsHalfAWidthFromSurfacesSeenAndPassesSpaceNotSeen) {
  // The wall along the path at y = 0.25 m is a surface over x = 2.15 to 2.85 m (seen face on);
  // elsewhere it was seen only at a grazing angle, and the space beyond it is hidden, not seen.
  // The route to a goal on the left keeps 0.3 m left of the surface, through the hidden space.
  const DenseGridMap map = one_view(true);
  const GazeChoice g = choose_gaze(map, query({4.5, 1.0}));
  ASSERT_FALSE(g.route.empty());
  int beside = 0;
  for (const Eigen::Vector2d& p : g.route) {
    if (p.x() > 2.2 && p.x() < 2.8) {
      ++beside;
      EXPECT_GT(p.y(), 0.25 + 0.3 - 0.03) << p.transpose();
    }
  }
  EXPECT_GE(beside, 25);
}

TEST(GazeTest, WhereTheRouteIsSeenFreeLowItLooksWhereItIsNotSeenUpToTheNarrowPosturesHeight) {
  const DenseGridMap map = one_view(false, 35);
  // Straight ahead in the wedge: seen free up to 1.1 m from 1.7 m on, so without z_seen_m no
  // target; with it at 1.5 m, the first place in the band, unseen from 1.225 m up.
  GazeQuery q = query({3.3, 0.0});
  const GazeChoice low = choose_gaze(map, q);
  ASSERT_FALSE(low.route.empty());
  EXPECT_FALSE(low.has_target);
  q.z_seen_m = 1.5;
  const GazeChoice high = choose_gaze(map, q);
  ASSERT_TRUE(high.has_target);
  EXPECT_TRUE(high.target_high);
  EXPECT_NEAR(high.target.x(), 1.7, 0.021);
  EXPECT_NEAR(high.target.y(), 0.0, 0.011);
  EXPECT_EQ(high.yaw_rad, 0.0);  // under min_turn_rad
  // The first place of the route in the band.
  for (const Eigen::Vector2d& p : high.route) {
    if (p.norm() >= 1.7) {
      EXPECT_EQ(p, high.target);
      break;
    }
  }
  // A seen height at or under the route's own heights adds nothing.
  q.z_seen_m = q.z_high_m;
  EXPECT_FALSE(choose_gaze(map, q).has_target);
  // A place unseen at the route's own heights comes first: toward the goal aside the target is
  // the same with or without z_seen_m, outside the wedge.
  for (const double side : {1.0, -1.0}) {
    GazeQuery a = query({4.5, side});
    const GazeChoice without = choose_gaze(map, a);
    a.z_seen_m = 1.5;
    const GazeChoice with = choose_gaze(map, a);
    ASSERT_TRUE(without.has_target);
    ASSERT_TRUE(with.has_target);
    EXPECT_FALSE(with.target_high);
    EXPECT_EQ(with.target, without.target);
    EXPECT_EQ(with.yaw_rad, without.yaw_rad);
    EXPECT_FALSE(in_wedge(with.target));
    EXPECT_GT(side * with.yaw_rad, 0.1);
  }
}

TEST(GazeTest, TheSwathLooksAcrossTheRouteWhereItsLineIsSeenFree) {
  // Straight ahead the route's line is seen free in the wedge (no target); a swath of 0.5 m
  // either side reaches past the wedge's edge (0.34 m at 1.7 m): the first place across the
  // route's first place in the band, outside the wedge on its left (the side looked at first),
  // is the target, and the head turns toward it.
  const DenseGridMap map = one_view(false);
  GazeQuery q = query({3.0, 0.0});
  EXPECT_FALSE(choose_gaze(map, q).has_target);
  q.swath_half_width_m = 0.5;
  const GazeChoice g = choose_gaze(map, q);
  ASSERT_TRUE(g.has_target);
  EXPECT_FALSE(g.target_high);
  std::printf("target (%.3f, %.3f) m, turn %.3f rad\n", g.target.x(), g.target.y(), g.yaw_rad);
  EXPECT_GE(g.target.x(), 1.69);
  EXPECT_LT(g.target.x(), 1.75);
  EXPECT_GT(g.target.y(), 0.2 * g.target.x());
  EXPECT_LT(g.target.y(), 0.5 + 0.011);
  EXPECT_FALSE(in_wedge(g.target));
  EXPECT_NEAR(g.yaw_rad, std::atan2(g.target.y(), g.target.x()), 1e-12);
  // The route is the same with or without the swath.
  EXPECT_EQ(g.route, choose_gaze(map, query({3.0, 0.0})).route);
  // Within the wedge's half-width at the band's near end (0.34 m), it adds nothing.
  q.swath_half_width_m = 0.3;
  EXPECT_FALSE(choose_gaze(map, q).has_target);
}

TEST(GazeTest, AGoalOnASurfaceEndsTheRouteWhereItsLineIsFree) {
  // The goal on the wall at 3.5 m (seen 0.7 m either side of the path): the route ends on the
  // goal's line just past the wall's end on the goal's side, not nowhere.
  const DenseGridMap map = one_view(false);
  for (const double side : {1.0, -1.0}) {
    const GazeChoice g = choose_gaze(map, query({3.5, side * 0.3}));
    ASSERT_FALSE(g.route.empty());
    EXPECT_NEAR(g.route.back().x(), 3.5, 0.011);
    EXPECT_GT(side * g.route.back().y(), 0.69);
    EXPECT_LT(side * g.route.back().y(), 0.8);
    EXPECT_TRUE(g.has_target);
    EXPECT_GT(side * g.yaw_rad, 0.1);
  }
}

TEST(GazeTest, TowardAPlaceTurnsByItsBearingCappedAndNotUnderTheLeastTurn) {
  GazeQuery q = query({4.5, 0.0});
  q.camera = Eigen::Vector3d(1, 1, 0.8);
  q.heading_rad = 0.1;
  EXPECT_EQ(gaze_toward(q, {3, 1.2}), 0.0);  // atan(0.1) - 0.1 = -0.0003: under 0.08
  EXPECT_NEAR(gaze_toward(q, {3, 1.5}), std::atan2(0.5, 2) - 0.1, 1e-12);  // 0.145
  EXPECT_NEAR(gaze_toward(q, {3, 0.4}), std::atan2(-0.6, 2) - 0.1, 1e-12);  // -0.392
  EXPECT_EQ(gaze_toward(q, {2, 3}), 0.4);   // capped
  EXPECT_EQ(gaze_toward(q, {2, -1}), -0.4);
  EXPECT_EQ(gaze_toward(q, {1, 1}), 0.0);   // at the camera
  q.max_rad = 0;
  EXPECT_EQ(gaze_toward(q, {2, 3}), 0.0);
}

TEST(GazeTest, BadQueriesAreNamed) {
  const DenseGridMap map = one_view(false);
  GazeQuery q = query({4.5, 1.0});
  q.max_rad = -0.1;
  q.half_width_m = -1;
  q.z_high_m = 1e12;
  q.z_seen_m = std::numeric_limits<double>::quiet_NaN();
  q.swath_half_width_m = 11;
  try {
    choose_gaze(map, q);
    FAIL() << "no error";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("gaze max = -0.1 (expected 0 to 1 rad)"), std::string::npos) << what;
    EXPECT_NE(what.find("gaze half-width = -1"), std::string::npos) << what;
    EXPECT_NE(what.find("gaze heights = 0.1:1e+12"), std::string::npos) << what;
    EXPECT_NE(what.find("gaze seen height = nan"), std::string::npos) << what;
    EXPECT_NE(what.find("gaze swath half-width = 11 (expected 0 to 10 m)"), std::string::npos)
        << what;
  }
}

}  // namespace
}  // namespace gridwalk::map
