// The map drawn as cells (Occupied opaque, Hidden and OutOfView see-through), by marching every
// pixel's ray through the grid cell by cell (Amanatides and Woo).
#include <algorithm>
#include <cmath>
#include <limits>

#include "gridwalk/core/error.hpp"
#include "gridwalk/core/parallel_rows.hpp"
#include "gridwalk/report/figures.hpp"

namespace gridwalk::report {

Eigen::Isometry3d look_at(const Eigen::Vector3d& eye, const Eigen::Vector3d& target) {
  const Eigen::Vector3d d = target - eye;
  if (!(d.norm() > 1e-9)) throw InputError("look_at: the eye is at the target");
  return sim::camera_pose(eye, std::atan2(d.y(), d.x()), std::atan2(-d.z(), d.head<2>().norm()));
}

cv::Mat3b render_map_view(const map::GridMap& m, const Eigen::Isometry3d& X_WC,
                          const sim::CameraModel& camera, const MapViewOptions& o) {
  camera.validate();
  if (o.threads < 1 || o.threads > 64)
    throw InputError("map view: threads = " + std::to_string(o.threads) + " (1 to 64)");
  const map::GridSpec g = m.bounds();
  const int W = camera.width_px, H = camera.height_px;
  const double f = camera.pinhole().fx_px, cx = camera.pinhole().cx_px, cy = camera.pinhole().cy_px;
  const Eigen::Vector3d lo = g.min_corner(), hi = g.max_corner();
  const Eigen::Vector3d o_W = X_WC.translation();
  const Eigen::Matrix3d R = X_WC.linear();
  // 0 transparent, 1 occupied, 2 hidden, 3 out of view.
  auto kind = [&](std::uint32_t raw) -> int {
    const map::CellState s = map::cell::state(raw);
    if (s == map::CellState::kOutOfView) return o.out_of_view ? 3 : 0;
    if (s == map::CellState::kHidden) return o.hidden ? 2 : 0;
    if (s == map::CellState::kObserved && m.occupancy_of_raw(raw) == map::Occupancy::kOccupied)
      return o.occupied ? 1 : 0;
    return 0;
  };
  const Eigen::Vector3d colour[4] = {Eigen::Vector3d::Zero(), Eigen::Vector3d(40, 50, 215),
                                     Eigen::Vector3d(210, 90, 40), Eigen::Vector3d(60, 170, 60)};
  const double alpha[4] = {0, 1.0, o.hidden_alpha, o.out_of_view_alpha};
  const double shade[3] = {0.8, 0.65, 1.0};  // faces across x, y, z
  const Eigen::Vector3d background(250, 250, 250);
  cv::Mat3b image(H, W);
  const double inf = std::numeric_limits<double>::infinity();
  auto rows = [&](int y0, int y1) {
    map::CellReader reader(m);
    for (int y = y0; y < y1; ++y) {
      for (int x = 0; x < W; ++x) {
        const Eigen::Vector3d d = R * Eigen::Vector3d((x - cx) / f, (y - cy) / f, 1.0);
        // Where the ray enters and leaves the grid.
        double t0 = 0, t1 = inf;
        int entry_axis = 2;
        for (int a = 0; a < 3; ++a) {
          if (std::abs(d[a]) < 1e-12) {
            if (o_W[a] < lo[a] || o_W[a] > hi[a]) t0 = inf;
            continue;
          }
          double ta = (lo[a] - o_W[a]) / d[a], tb = (hi[a] - o_W[a]) / d[a];
          if (ta > tb) std::swap(ta, tb);
          if (ta > t0) {
            t0 = ta;
            entry_axis = a;
          }
          t1 = std::min(t1, tb);
        }
        Eigen::Vector3d acc = Eigen::Vector3d::Zero();
        double acc_alpha = 0;
        if (t0 < t1 && g.cell_count() > 0) {
          const Eigen::Vector3d p = o_W + (t0 + 1e-9) * d;
          int c[3], step[3];
          double t_next[3], t_delta[3];
          for (int a = 0; a < 3; ++a) {
            c[a] = std::clamp(static_cast<int>(std::floor((p[a] - lo[a]) / g.resolution)), 0,
                              g.size[a] - 1);
            step[a] = d[a] > 0 ? 1 : -1;
            if (std::abs(d[a]) < 1e-12) {
              t_next[a] = t_delta[a] = inf;
            } else {
              const double boundary = lo[a] + (c[a] + (d[a] > 0 ? 1 : 0)) * g.resolution;
              t_next[a] = (boundary - o_W[a]) / d[a];
              t_delta[a] = g.resolution / std::abs(d[a]);
            }
          }
          int previous = 0, axis = entry_axis;
          while (acc_alpha < 0.995) {
            const int k = kind(reader.raw(map::CellKey{c[0], c[1], c[2]}));
            if (k != 0 && k != previous) {
              const double a_k = alpha[k];
              acc += (1 - acc_alpha) * a_k * shade[axis] * colour[k];
              acc_alpha += (1 - acc_alpha) * a_k;
            }
            previous = k;
            axis = t_next[0] < t_next[1] ? (t_next[0] < t_next[2] ? 0 : 2)
                                         : (t_next[1] < t_next[2] ? 1 : 2);
            c[axis] += step[axis];
            if (c[axis] < 0 || c[axis] >= g.size[axis]) break;
            t_next[axis] += t_delta[axis];
          }
        }
        const Eigen::Vector3d px = acc + (1 - acc_alpha) * background;
        image(y, x) = cv::Vec3b(cv::saturate_cast<std::uint8_t>(px[0]),
                                cv::saturate_cast<std::uint8_t>(px[1]),
                                cv::saturate_cast<std::uint8_t>(px[2]));
      }
    }
  };
  parallel_rows(H, o.threads, rows);
  return image;
}

}  // namespace gridwalk::report
