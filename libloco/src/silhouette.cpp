#include "gridwalk/loco/silhouette.hpp"

#include <algorithm>
#include <limits>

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

}  // namespace gridwalk::loco
