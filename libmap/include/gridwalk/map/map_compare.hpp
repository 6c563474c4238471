#pragma once
/// @file
/// Comparing maps cell by cell, and scoring a map against the true surfaces of a scene.

#include <array>
#include <functional>

#include "gridwalk/map/dense_map.hpp"

namespace gridwalk::map {

/// What a map says at a point (a dense map, an OctoMap, ...).
using OccupancyAt = std::function<Occupancy(const Eigen::Vector3d& p_W)>;

/// A map's answer at a point (unknown where it stores nothing). The map must outlive it.
OccupancyAt occupancy_of(const GridMap& map);

/// Cell-by-cell agreement of two maps over the centres of a grid.
struct Agreement {
  std::int64_t cells = 0;
  /// counts[a][b]: map A says a, map B says b (indices: Occupancy values unknown, free, occupied).
  std::array<std::array<std::int64_t, 3>, 3> counts{};
  /// Occupied in both / occupied in either (Jaccard index of the occupied sets).
  double occupied_jaccard = 0;
  /// Of the cells both maps know (free or occupied), the share on which they agree.
  double known_agreement = 0;
};
Agreement compare_maps(const GridSpec& cells, const OccupancyAt& a, const OccupancyAt& b);

/// Precision and recall of occupied cells against true surfaces. An occupied cell is right when
/// its centre lies within tolerance_cells x resolution of a surface. A surface cell (one the
/// surface passes through: centre within half a cell) that the map knows (free or occupied) is
/// found when an occupied cell lies within tolerance_cells of it.
struct SurfaceScore {
  std::int64_t occupied = 0, correct = 0;
  std::int64_t surface_known = 0, surface_found = 0;
  double precision = 0, recall = 0;
  /// Extent of the occupied cells, excluding those within one cell of the floor [m].
  Eigen::Vector3d occupied_min = Eigen::Vector3d::Zero(), occupied_max = Eigen::Vector3d::Zero();
};
SurfaceScore score_surfaces(const GridSpec& cells, const OccupancyAt& map,
                            const std::function<double(const Eigen::Vector3d&)>& surface_distance,
                            int tolerance_cells);

}  // namespace gridwalk::map
