#include "gridwalk/loco/silhouette.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "gridwalk/core/error.hpp"

namespace gridwalk::loco {

Silhouette silhouette(const RobotModel& model, const Posture& posture, double yaw) {
  return silhouette(RobotState(model, posture), yaw);
}

Silhouette silhouette(const RobotState& state, double yaw) {
  const RobotModel& model = state.model();
  const Eigen::Vector3d o = state.posture().X_WB.translation();
  const Eigen::Vector2d fwd(std::cos(yaw), std::sin(yaw)), left(-std::sin(yaw), std::cos(yaw));
  double lo = std::numeric_limits<double>::infinity(), hi = -lo, top = -lo, front = -lo, back = lo;
  for (const LinkBox& b : model.collision_boxes()) {
    const Eigen::Isometry3d X = state.link_pose(b.link) * b.X_LG;
    for (int c = 0; c < 8; ++c) {
      const Eigen::Vector3d corner(((c & 1) ? 0.5 : -0.5) * b.size.x(),
                                   ((c & 2) ? 0.5 : -0.5) * b.size.y(),
                                   ((c & 4) ? 0.5 : -0.5) * b.size.z());
      const Eigen::Vector3d p = X * corner - o;
      const double across = left.dot(p.head<2>()), along = fwd.dot(p.head<2>());
      lo = std::min(lo, across);
      hi = std::max(hi, across);
      front = std::max(front, along);
      back = std::min(back, along);
      top = std::max(top, p.z() + o.z());
    }
  }
  Silhouette s;
  s.width = hi - lo;
  s.height = top;
  s.left = hi;
  s.right = lo;
  s.front = front;
  s.back = back;
  return s;
}

std::map<int, double> height_bins(const RobotState& state, double yaw, double bin_m, int pieces) {
  if (!(bin_m > 0) || !std::isfinite(bin_m))
    throw InputError("height bins: bin length " + format_number(bin_m) + " m must be > 0");
  if (pieces < 1)
    throw InputError("height bins: pieces " + std::to_string(pieces) + " must be >= 1");
  const RobotModel& model = state.model();
  const Eigen::Vector2d fwd(std::cos(yaw), std::sin(yaw));
  std::map<int, double> top;
  for (const LinkBox& b : model.collision_boxes()) {
    const Eigen::Isometry3d X = state.link_pose(b.link) * b.X_LG;
    const Eigen::Vector3d piece = b.size / pieces;
    for (int i = 0; i < pieces; ++i)
      for (int j = 0; j < pieces; ++j)
        for (int k = 0; k < pieces; ++k) {
          const Eigen::Vector3d lo = -0.5 * b.size + Eigen::Vector3d(i, j, k).cwiseProduct(piece);
          double front = -std::numeric_limits<double>::infinity(), back = -front, z = front;
          for (int c = 0; c < 8; ++c) {
            const Eigen::Vector3d corner =
                lo + Eigen::Vector3d((c & 1) ? piece.x() : 0.0, (c & 2) ? piece.y() : 0.0,
                                     (c & 4) ? piece.z() : 0.0);
            const Eigen::Vector3d p = X * corner;
            const double along = fwd.dot(p.head<2>());
            front = std::max(front, along);
            back = std::min(back, along);
            z = std::max(z, p.z());
          }
          const int k0 = static_cast<int>(std::floor(back / bin_m));
          const int k1 = static_cast<int>(std::floor(front / bin_m));
          for (int q = k0; q <= k1; ++q) {
            auto [it, added] = top.emplace(q, z);
            if (!added) it->second = std::max(it->second, z);
          }
        }
  }
  return top;
}

}  // namespace gridwalk::loco
