#include "gridwalk/map/map_compare.hpp"

#include <algorithm>
#include <limits>
#include <vector>

#include "gridwalk/core/error.hpp"
#include "gridwalk/map/sparse_map.hpp"

namespace gridwalk::map {

OccupancyAt occupancy_of(const GridMap& map) {
  if (const auto* dense = dynamic_cast<const DenseGridMap*>(&map)) {
    return [dense](const Eigen::Vector3d& p) {
      CellKey c;
      if (!dense->spec().key_of(p, &c)) return Occupancy::kUnknown;
      return dense->occupancy(dense->spec().index(c));
    };
  }
  if (const auto* sparse = dynamic_cast<const SparseGridMap*>(&map)) {
    return [sparse](const Eigen::Vector3d& p) {
      return sparse->occupancy_of_raw(sparse->raw_at_lattice(sparse->lattice_key_of(p)));
    };
  }
  return [&map](const Eigen::Vector3d& p) { return map.occupancy_at(p); };
}

Agreement compare_maps(const GridSpec& g, const OccupancyAt& a, const OccupancyAt& b) {
  Agreement r;
  r.cells = g.cell_count();
  for (std::int64_t i = 0; i < r.cells; ++i) {
    const Eigen::Vector3d c = g.center(i);
    ++r.counts[static_cast<int>(a(c))][static_cast<int>(b(c))];
  }
  const auto occ = static_cast<int>(Occupancy::kOccupied), fr = static_cast<int>(Occupancy::kFree),
             unk = static_cast<int>(Occupancy::kUnknown);
  const std::int64_t both = r.counts[occ][occ];
  const std::int64_t either =
      both + r.counts[occ][fr] + r.counts[occ][unk] + r.counts[fr][occ] + r.counts[unk][occ];
  r.occupied_jaccard = either > 0 ? static_cast<double>(both) / either : 1.0;
  const std::int64_t known =
      r.counts[occ][occ] + r.counts[occ][fr] + r.counts[fr][occ] + r.counts[fr][fr];
  r.known_agreement =
      known > 0 ? static_cast<double>(r.counts[occ][occ] + r.counts[fr][fr]) / known : 1.0;
  return r;
}

SurfaceScore score_surfaces(const GridSpec& g, const OccupancyAt& map,
                            const std::function<double(const Eigen::Vector3d&)>& surface_distance,
                            int tolerance_cells) {
  if (tolerance_cells < 0)
    throw InputError("tolerance-cells = " + std::to_string(tolerance_cells) + " (expected >= 0)");
  SurfaceScore s;
  const std::int64_t n = g.cell_count();
  std::vector<std::uint8_t> occupied(static_cast<std::size_t>(n), 0),
      surface(static_cast<std::size_t>(n), 0);
  const double right = tolerance_cells * g.resolution + 1e-9, through = 0.5 * g.resolution + 1e-9;
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (std::int64_t i = 0; i < n; ++i) {
    const Eigen::Vector3d c = g.center(i);
    const Occupancy o = map(c);
    const double d = surface_distance(c);
    if (o == Occupancy::kOccupied) {
      occupied[i] = 1;
      ++s.occupied;
      s.correct += d <= right;
      if (c.z() > 1.5 * g.resolution) {
        lo = lo.cwiseMin(c);
        hi = hi.cwiseMax(c);
      }
    }
    if (o != Occupancy::kUnknown && d <= through) surface[i] = 1;
  }
  const int t = tolerance_cells;
  for (std::int64_t i = 0; i < n; ++i) {
    if (!surface[i]) continue;
    ++s.surface_known;
    const CellKey c = g.key(i);
    bool found = false;
    for (int dk = -t; dk <= t && !found; ++dk) {
      for (int dj = -t; dj <= t && !found; ++dj) {
        for (int di = -t; di <= t && !found; ++di) {
          const CellKey q{c.i + di, c.j + dj, c.k + dk};
          if (q.i < 0 || q.j < 0 || q.k < 0 || q.i >= g.size.x() || q.j >= g.size.y() ||
              q.k >= g.size.z())
            continue;
          found = occupied[g.index(q)] != 0;
        }
      }
    }
    s.surface_found += found;
  }
  s.precision = s.occupied > 0 ? static_cast<double>(s.correct) / s.occupied : 0.0;
  s.recall = s.surface_known > 0 ? static_cast<double>(s.surface_found) / s.surface_known : 0.0;
  if (std::isfinite(lo.x())) {
    s.occupied_min = lo.array() - 0.5 * g.resolution;
    s.occupied_max = hi.array() + 0.5 * g.resolution;
  }
  return s;
}

}  // namespace gridwalk::map
