#include "gridwalk/map/grid_map.hpp"

#include <cmath>

#include "gridwalk/core/atomic_file.hpp"
#include "gridwalk/core/error.hpp"
#include "gridwalk/map/dense_map.hpp"
#include "gridwalk/map/sparse_map.hpp"
#include "map_file.hpp"
#include "map_traversal.hpp"

namespace gridwalk::map {

const char* frame_label_name(FrameLabel l) {
  switch (l) {
    case FrameLabel::kOutOfView:
      return "OutOfView";
    case FrameLabel::kOccupied:
      return "Occupied";
    case FrameLabel::kVacant:
      return "Vacant";
    case FrameLabel::kHidden:
      return "Hidden";
    case FrameLabel::kUnknown:
      return "Unknown";
  }
  return "?";
}

const char* cell_state_name(CellState s) {
  switch (s) {
    case CellState::kOutOfView:
      return "OutOfView";
    case CellState::kObserved:
      return "Observed";
    case CellState::kHidden:
      return "Hidden";
    case CellState::kUnknown:
      return "Unknown";
  }
  return "?";
}

const char* map_layout_name(MapLayout layout) {
  return layout == MapLayout::kDense ? "dense" : "sparse";
}

void MapOptions::validate() const {
  FieldErrors e;
  if (!(band_near_m > 0) || !std::isfinite(band_near_m))
    e.add("band near", format_number(band_near_m), "> 0");
  if (!(band_far_m > band_near_m) || !std::isfinite(band_far_m))
    e.add("band far", format_number(band_far_m), "> band near, finite");
  if (!(p_thd_pct >= 0 && p_thd_pct <= 100))
    e.add("p-thd", format_number(p_thd_pct), "0 to 100 (%)");
  if (!(tolerance_m < 0 || (tolerance_m > 0 && std::isfinite(tolerance_m)))) {
    e.add("tolerance", format_number(tolerance_m), "> 0 (or < 0 for the resolution)");
  }
  if (threads < 1 || threads > 256) e.add("threads", std::to_string(threads), "1 to 256");
  e.throw_if_any("bad map options");
}

namespace detail {
void check_depth_frame(const DepthFrame& f) {
  FieldErrors e;
  if (f.depth_m.empty()) e.add("depth", "empty", "an image");
  if (f.camera.width_px != f.depth_m.cols || f.camera.height_px != f.depth_m.rows) {
    e.add("camera size",
          std::to_string(f.camera.width_px) + "x" + std::to_string(f.camera.height_px),
          "the depth image's " + std::to_string(f.depth_m.cols) + "x" +
              std::to_string(f.depth_m.rows));
  }
  if (!(f.camera.fx_px > 0) || !(f.camera.fy_px > 0))
    e.add("focal length", format_number(f.camera.fx_px), "> 0");
  if (!f.X_WC.matrix().allFinite()) e.add("pose", "non-finite", "finite");
  e.throw_if_any("bad depth frame");
}
}  // namespace detail

void GridMap::set_p_thd(double p_thd_pct) {
  MapOptions o = options_;
  o.p_thd_pct = p_thd_pct;
  o.validate();
  options_ = o;
}

std::uint32_t GridMap::raw_at(const CellKey& k) const {
  CellBlockView b;
  return find_block(k, &b) ? b.at(k) : 0u;
}

Occupancy GridMap::occupancy_at(const Eigen::Vector3d& p_W) const {
  CellKey k;
  if (!bounds().key_of(p_W, &k)) return Occupancy::kUnknown;
  return occupancy_of_raw(raw_at(k));
}

MapStats GridMap::stats() const {
  MapStats s;
  const double p_thd = options_.p_thd_pct;
  for_each_block([&](const CellBlockView& b) {
    const std::int64_t n = static_cast<std::int64_t>(b.size.x()) * b.size.y() * b.size.z();
    s.cells += n;
    for (std::int64_t i = 0; i < n; ++i) {
      const std::uint32_t raw = b.cells[i];
      switch (cell::state(raw)) {
        case CellState::kOutOfView:
          ++s.out_of_view;
          break;
        case CellState::kObserved:
          ++s.observed;
          if (cell::occupancy(raw, p_thd) == Occupancy::kOccupied)
            ++s.occupied;
          else
            ++s.free;
          break;
        case CellState::kHidden:
          ++s.hidden;
          break;
        case CellState::kUnknown:
          ++s.unknown;
          break;
      }
    }
  });
  return s;
}

void GridMap::for_each_known(
    const std::function<void(const Eigen::Vector3d&, Occupancy)>& visit) const {
  const GridSpec g = bounds();
  const double p_thd = options_.p_thd_pct;
  for_each_block([&](const CellBlockView& b) {
    std::int64_t i = 0;
    for (int z = 0; z < b.size.z(); ++z) {
      for (int y = 0; y < b.size.y(); ++y) {
        for (int x = 0; x < b.size.x(); ++x, ++i) {
          const Occupancy o = cell::occupancy(b.cells[i], p_thd);
          if (o == Occupancy::kUnknown) continue;
          visit(g.center(CellKey{b.first.i + x, b.first.j + y, b.first.k + z}), o);
        }
      }
    }
  });
}

void GridMap::for_each_occupied(const std::function<void(const Eigen::Vector3d&)>& visit) const {
  for_each_known([&](const Eigen::Vector3d& p, Occupancy o) {
    if (o == Occupancy::kOccupied) visit(p);
  });
}

std::unique_ptr<GridMap> load_grid_map(const std::string& path) {
  const std::string bytes = read_file(path);
  if (detail::map_file_version(bytes) == detail::kSparseMapFileVersion)
    return std::make_unique<SparseGridMap>(SparseGridMap::parse(bytes, path));
  return std::make_unique<DenseGridMap>(DenseGridMap::parse(bytes, path));
}

}  // namespace gridwalk::map
