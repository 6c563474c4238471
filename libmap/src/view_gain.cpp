#include "gridwalk/map/view_gain.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <optional>
#include <opencv2/imgproc.hpp>
#include <queue>

#include "gridwalk/core/error.hpp"

namespace gridwalk::map {

void GazeQuery::validate() const {
  FieldErrors e;
  if (!std::isfinite(heading_rad)) e.add("gaze heading", format_number(heading_rad), "finite");
  if (!camera.allFinite() || camera.cwiseAbs().maxCoeff() > 1e6)
    e.add("gaze camera", "not finite or beyond 1e6 m", "a position within 1e6 m");
  if (!start.allFinite() || start.cwiseAbs().maxCoeff() > 1e6)
    e.add("gaze start", "not finite or beyond 1e6 m", "a position within 1e6 m");
  if (!goal.allFinite() || goal.cwiseAbs().maxCoeff() > 1e6)
    e.add("gaze goal", "not finite or beyond 1e6 m", "a position within 1e6 m");
  if (!(band_near_m >= 0 && band_far_m > band_near_m) || !std::isfinite(band_far_m))
    e.add("gaze band", format_number(band_near_m) + ":" + format_number(band_far_m),
          "0 <= near < far [m]");
  if (!(z_high_m > z_low_m) || !(std::abs(z_low_m) <= 1e6) || !(std::abs(z_high_m) <= 1e6))
    e.add("gaze heights", format_number(z_low_m) + ":" + format_number(z_high_m),
          "low < high, within 1e6 m");
  if (!(std::abs(z_seen_m) <= 1e6))
    e.add("gaze seen height", format_number(z_seen_m), "within 1e6 m");
  if (!(half_width_m >= 0 && half_width_m <= 10))
    e.add("gaze half-width", format_number(half_width_m), "0 to 10 m");
  if (!(swath_half_width_m >= 0 && swath_half_width_m <= 10))
    e.add("gaze swath half-width", format_number(swath_half_width_m), "0 to 10 m");
  if (!(near_cost >= 1) || !std::isfinite(near_cost))
    e.add("gaze near cost", format_number(near_cost), ">= 1");
  if (!(min_turn_rad >= 0) || !std::isfinite(min_turn_rad))
    e.add("gaze min turn", format_number(min_turn_rad), ">= 0 rad");
  if (!(max_rad >= 0 && max_rad <= 1.0)) e.add("gaze max", format_number(max_rad), "0 to 1 rad");
  e.throw_if_any("bad gaze query");
}

namespace {

// kSeenLow: seen free at the route's heights, not up to z_seen_m.
enum Column : std::uint8_t { kSeenFree = 0, kSeenLow, kNotSeen, kBlocking };

std::size_t at(std::int64_t u) { return static_cast<std::size_t>(u); }

// The columns of the map between the heights: blocking (a surface at the route's heights), seen
// free, or not seen; and of those seen free, whether every cell up to z_seen_m was observed
// (free or a surface: looking again shows nothing new); over the cells layer by layer, as they
// are stored.
std::vector<std::uint8_t> classify_columns(const DenseGridMap& map, const GazeQuery& q) {
  const GridSpec& spec = map.spec();
  const double r = spec.resolution;
  const int nx = spec.size.x(), ny = spec.size.y(), nz = spec.size.z();
  auto layer_at_or_above = [&](double z) {
    return std::max(0, static_cast<int>(std::ceil((z - spec.origin.z()) / r - 1e-9)));
  };
  auto layer_at_or_below = [&](double z) {
    return std::min(nz - 1, static_cast<int>(std::floor((z - spec.origin.z()) / r + 1e-9)));
  };
  const int k0 = layer_at_or_above(q.z_low_m), k1 = layer_at_or_below(q.z_high_m);
  const int k2 = q.z_seen_m > q.z_high_m ? layer_at_or_below(q.z_seen_m) : k1;
  const std::size_t n = static_cast<std::size_t>(nx) * ny;
  std::vector<std::uint8_t> column(n, k1 >= k0 ? kSeenFree : kNotSeen);
  for (int k = k0; k <= k1; ++k) {
    const std::int64_t layer = static_cast<std::int64_t>(n) * k;
    for (std::size_t u = 0; u < n; ++u) {
      if (column[u] == kBlocking) continue;
      const std::int64_t c = layer + static_cast<std::int64_t>(u);
      if (map.state(c) != CellState::kObserved) {
        column[u] = kNotSeen;
      } else if (map.occupancy(c) == Occupancy::kOccupied) {
        column[u] = kBlocking;
      }
    }
  }
  for (int k = std::max(k0, k1 + 1); k <= k2; ++k) {
    const std::int64_t layer = static_cast<std::int64_t>(n) * k;
    for (std::size_t u = 0; u < n; ++u) {
      if (column[u] != kSeenFree) continue;
      const std::int64_t c = layer + static_cast<std::int64_t>(u);
      if (map.state(c) != CellState::kObserved) column[u] = kSeenLow;
    }
  }
  return column;
}

// The route's cells from start to the goal's line (empty where none): shortest over columns
// not blocking, 8-connected, those nearer than the half-width to a blocking one (or the map's
// side) near_cost times as dear; it ends where the goal's line (its column of cells) is cheapest
// to reach counting the way along the line to the goal as near_cost a cell (at the goal itself
// where it can be reached; a speckle on the goal's own cell does not hide the route).
std::vector<std::int32_t> route_cells(const std::vector<std::uint8_t>& column, int nx, int ny,
                                      double keep_cells, double near_cost, std::int32_t start,
                                      std::int32_t goal_cell) {
  cv::Mat1b clear(ny + 2, nx + 2, std::uint8_t{0});  // 0: blocking or outside the map
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i)
      if (column[static_cast<std::size_t>(j) * nx + i] != kBlocking) clear(j + 1, i + 1) = 255;
  cv::Mat1f distance;  // to the nearest blocking column or the map's side [cells]
  cv::distanceTransform(clear, distance, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  std::vector<double> cost(column.size(), std::numeric_limits<double>::infinity());
  std::vector<std::int32_t> from(column.size(), -1);
  using Item = std::pair<double, std::int32_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> open;
  cost[at(start)] = 0;
  open.push({0.0, start});
  while (!open.empty()) {
    const auto [c, u] = open.top();
    open.pop();
    if (c > cost[at(u)]) continue;
    const int ui = u % nx, uj = u / nx;
    for (int dj = -1; dj <= 1; ++dj) {
      for (int di = -1; di <= 1; ++di) {
        if (di == 0 && dj == 0) continue;
        const int vi = ui + di, vj = uj + dj;
        if (vi < 0 || vj < 0 || vi >= nx || vj >= ny) continue;
        const std::int32_t v = vj * nx + vi;
        if (column[at(v)] == kBlocking) continue;
        const double step = (di != 0 && dj != 0 ? M_SQRT2 : 1.0) *
                            (distance(vj + 1, vi + 1) < keep_cells ? near_cost : 1.0);
        if (c + step < cost[at(v)]) {
          cost[at(v)] = c + step;
          from[at(v)] = u;
          open.push({c + step, v});
        }
      }
    }
  }
  std::vector<std::int32_t> cells;
  const int gi = goal_cell % nx, gj = goal_cell / nx;
  std::int32_t goal = -1;
  double best = std::numeric_limits<double>::infinity();
  for (int j = 0; j < ny; ++j) {
    const std::int32_t u = j * nx + gi;
    const double c = cost[at(u)] + near_cost * std::abs(j - gj);
    if (c < best) {
      best = c;
      goal = u;
    }
  }
  if (goal < 0) return cells;
  for (std::int32_t u = goal; u >= 0; u = from[at(u)]) cells.push_back(u);
  std::reverse(cells.begin(), cells.end());
  return cells;
}

}  // namespace

GazeChoice choose_gaze(const DenseGridMap& map, const GazeQuery& q) {
  q.validate();
  GazeChoice out;
  const GridSpec& spec = map.spec();
  const double r = spec.resolution;
  const int nx = spec.size.x(), ny = spec.size.y(), nz = spec.size.z();
  if (nx < 1 || ny < 1 || nz < 1) return out;
  const std::vector<std::uint8_t> column = classify_columns(map, q);
  auto cell_of = [&](const Eigen::Vector2d& p) {
    const int i = std::clamp(static_cast<int>(std::lround((p.x() - spec.origin.x()) / r)), 0, nx - 1);
    const int j = std::clamp(static_cast<int>(std::lround((p.y() - spec.origin.y()) / r)), 0, ny - 1);
    return static_cast<std::int32_t>(j * nx + i);
  };
  const std::vector<std::int32_t> cells = route_cells(
      column, nx, ny, q.half_width_m / r, q.near_cost, cell_of(q.start), cell_of(q.goal));
  if (cells.empty()) return out;
  const Eigen::Vector2d cam = q.camera.head<2>();
  // Within the band by its distance across the floor (the band is depth along the view: a
  // place off the view's axis is labelled from a little further on).
  auto in_band = [&](const Eigen::Vector2d& p) {
    const double d = (p - cam).norm();
    return d >= q.band_near_m && d <= q.band_far_m;
  };
  std::optional<Eigen::Vector2d> high;  // the first place seen free only low
  auto centre = [&](std::int32_t u) {
    return Eigen::Vector2d(spec.origin.head<2>() +
                           r * Eigen::Vector2d(u % nx, static_cast<double>(u / nx)));
  };
  const int across = static_cast<int>(std::floor(q.swath_half_width_m / r + 1e-9));
  // Whether no blocking column stands between the camera and column (ci, cj) across the floor: a
  // place across the route hidden behind a surface is not looked at from here.
  const double cam_i = (cam.x() - spec.origin.x()) / r, cam_j = (cam.y() - spec.origin.y()) / r;
  auto in_sight = [&](int ci, int cj) {
    const double di = ci - cam_i, dj = cj - cam_j;
    const int n_steps = static_cast<int>(std::ceil(2 * std::max(std::abs(di), std::abs(dj))));
    for (int t = 1; t < n_steps; ++t) {
      const double u = static_cast<double>(t) / n_steps;
      const int i = static_cast<int>(std::lround(cam_i + u * di));
      const int j = static_cast<int>(std::lround(cam_j + u * dj));
      if ((i == ci && j == cj) || i < 0 || j < 0 || i >= nx || j >= ny) continue;
      if (column[static_cast<std::size_t>(j) * nx + i] == kBlocking) return false;
    }
    return true;
  };
  for (std::size_t i = 0; i < cells.size(); ++i) {
    const std::int32_t u = cells[i];
    const Eigen::Vector2d p = centre(u);
    out.route.push_back(p);
    if (out.has_target || !in_band(p)) continue;
    // The route's cell, then the cells across it out to the swath's half-width, nearest first.
    Eigen::Vector2d along =
        centre(cells[std::min(i + 1, cells.size() - 1)]) - centre(cells[i > 0 ? i - 1 : 0]);
    if (along.squaredNorm() == 0) along = Eigen::Vector2d::UnitX();
    const Eigen::Vector2d side = Eigen::Vector2d(-along.y(), along.x()).normalized();
    bool stopped[2] = {false, false};  // a surface across ends that side
    for (int k = 0; k <= across && !out.has_target; ++k) {
      for (int s = 0; s < 2 && !out.has_target; ++s) {
        if (stopped[s] || (k == 0 && s == 1)) continue;
        const Eigen::Vector2d c2 = p + (s == 0 ? 1.0 : -1.0) * k * r * side;
        const int ci = static_cast<int>(std::lround((c2.x() - spec.origin.x()) / r));
        const int cj = static_cast<int>(std::lround((c2.y() - spec.origin.y()) / r));
        if (ci < 0 || cj < 0 || ci >= nx || cj >= ny) {
          stopped[s] = true;
          continue;
        }
        const std::uint8_t col = column[static_cast<std::size_t>(cj) * nx + ci];
        if (col == kBlocking) {
          stopped[s] = true;
          continue;
        }
        if (col == kSeenFree) continue;
        const Eigen::Vector2d at_cell = centre(cj * nx + ci);
        if (!in_band(at_cell) || (k > 0 && !in_sight(ci, cj))) continue;
        if (col == kSeenLow) {
          if (!high) high = at_cell;
          continue;
        }
        out.has_target = true;
        out.target = at_cell;
      }
    }
  }
  // Else, the first place seen free low but not up to the narrowest posture's height.
  if (!out.has_target && high) {
    out.has_target = out.target_high = true;
    out.target = *high;
  }
  if (out.has_target) out.yaw_rad = gaze_toward(q, out.target);
  return out;
}

double gaze_toward(const GazeQuery& q, const Eigen::Vector2d& place) {
  const Eigen::Vector2d to = place - q.camera.head<2>();
  if (!(q.max_rad > 0) || to.squaredNorm() == 0) return 0;
  const double turn = std::remainder(std::atan2(to.y(), to.x()) - q.heading_rad, 2 * M_PI);
  return std::abs(turn) >= q.min_turn_rad ? std::clamp(turn, -q.max_rad, q.max_rad) : 0.0;
}

}  // namespace gridwalk::map
