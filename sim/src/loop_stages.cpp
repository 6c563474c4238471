#include "gridwalk/sim/loop_stages.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

namespace gridwalk::sim {

Eigen::Vector3d apply_planar(const Eigen::Vector3d& D, const Eigen::Vector3d& p) {
  const double c = std::cos(D.z()), s = std::sin(D.z());
  return Eigen::Vector3d(D.x() + c * p.x() - s * p.y(), D.y() + s * p.x() + c * p.y(),
                         p.z() + D.z());
}

Eigen::Vector3d invert_planar(const Eigen::Vector3d& D) {
  const double c = std::cos(D.z()), s = std::sin(D.z());
  return Eigen::Vector3d(-(c * D.x() + s * D.y()), -(-s * D.x() + c * D.y()), -D.z());
}

Eigen::Vector3d soles_motion(const Eigen::Vector3d a[2], const Eigen::Vector3d b[2]) {
  const double yaw = std::atan2(std::sin(b[0].z() - a[0].z()) + std::sin(b[1].z() - a[1].z()),
                                std::cos(b[0].z() - a[0].z()) + std::cos(b[1].z() - a[1].z()));
  const Eigen::Vector2d ma = 0.5 * (a[0].head<2>() + a[1].head<2>()),
                        mb = 0.5 * (b[0].head<2>() + b[1].head<2>());
  const Eigen::Vector2d t = mb - Eigen::Rotation2Dd(yaw) * ma;
  return Eigen::Vector3d(t.x(), t.y(), yaw);
}

ProgressMonitor::ProgressMonitor(double min_progress_m, double goal_x_m, double goal_y_m,
                                 double goal_tolerance_m, double y_start_m)
    : min_progress_(min_progress_m),
      goal_x_(goal_x_m),
      goal_y_(goal_y_m),
      goal_tolerance_(goal_tolerance_m),
      y_last_further_(y_start_m) {}

int ProgressMonitor::update(double x, double y) {
  // Further along, or closer across to the goal's line at the goal's x.
  const double off_goal = std::abs(y - goal_y_);
  const bool at_goal_x = x >= goal_x_ - goal_tolerance_;
  const bool closer = at_goal_x && off_goal < nearest_goal_y_ - 1e-3;
  const bool further = x > furthest_x_ + min_progress_;
  // Sideways from where the robot last got further: further across than ever since.
  const double across = std::abs(y - y_last_further_);
  const bool aside = !further && across > widest_aside_ + min_progress_;
  stalled_ = further || closer || aside ? 0 : stalled_ + 1;
  if (further || closer) furthest_x_ = std::max(furthest_x_, x);
  if (further) {
    y_last_further_ = y;
    widest_aside_ = 0;
  } else if (aside) {
    widest_aside_ = across;
  }
  if (at_goal_x) nearest_goal_y_ = std::min(nearest_goal_y_, off_goal);
  return stalled_;
}

double observe_distance(double band_near_m, double band_far_m, double cover_m, double margin_m) {
  // A view that covers the heights nowhere in the band holds as far back as the band lets it.
  const double far = std::max(band_near_m, band_far_m - margin_m);
  const double d = std::isnan(cover_m) ? band_near_m : std::clamp(cover_m, band_near_m, far);
  return d + margin_m;
}

void HoldTracker::update(bool held, bool blocked, double block_x) {
  // (Where the path is blocked moves back and forth between slices as the views come in: where
  // some posture stands across and where none does.) A NaN place is not the same.
  const bool same = blocked && std::abs(block_x - block_x_) < kHoldPlaceTolerance;
  if (held) {
    held_ = same ? held_ + 1 : 1;
    block_x_ = block_x;
  } else if (!same) {
    held_ = 0;
    block_x_ = std::numeric_limits<double>::quiet_NaN();
  }
}

double limit_gaze(double wanted_rad, double walked_rad, double step_rad) {
  const double g = std::clamp(wanted_rad, walked_rad - step_rad, walked_rad + step_rad);
  return std::abs(g) < 1e-9 ? 0.0 : g;
}

double goal_past_obstacles(const loco::FreeSpaceGrid& g, double goal_y_m, const GoalRule& rule,
                           double* last_obstacle_x) {
  double last = -std::numeric_limits<double>::infinity();
  if (g.evidence.size() == g.free.size()) {
    const double r = g.resolution;
    auto cell = [&](double v, int a) {
      return static_cast<int>(std::lround((v - g.origin[a]) / r));
    };
    const int j0 = std::max(0, cell(goal_y_m - rule.half_width_m, 1));
    const int j1 = std::min(g.size.y() - 1, cell(goal_y_m + rule.half_width_m, 1));
    const int k0 = std::max(0, cell(rule.z_low_m, 2));
    const int k1 = std::min(g.size.z() - 1, cell(rule.z_high_m, 2));
    const auto occupied = static_cast<std::uint8_t>(loco::CellEvidence::kOccupied);
    const auto hidden = static_cast<std::uint8_t>(loco::CellEvidence::kHidden);
    for (int k = k0; k <= k1; ++k) {
      for (int j = j0; j <= j1; ++j) {
        const std::size_t row =
            static_cast<std::size_t>(g.size.x()) *
            (static_cast<std::size_t>(j) + static_cast<std::size_t>(g.size.y()) * k);
        for (int i = g.size.x() - 1; i >= 0; --i) {
          const double x_far = g.origin.x() + (i + 0.5) * r;
          if (x_far <= last) break;
          const std::uint8_t e = g.evidence[row + static_cast<std::size_t>(i)];
          if (e == occupied || e == hidden) {
            last = x_far;
            break;
          }
        }
      }
    }
  }
  if (last_obstacle_x) *last_obstacle_x = last;
  return std::max(rule.min_x_m, last + rule.rear_m + rule.past_m);
}

}  // namespace gridwalk::sim
