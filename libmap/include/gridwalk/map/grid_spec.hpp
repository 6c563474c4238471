#pragma once
/// @file
/// The geometry of a dense 3D grid: where its cells are in the world frame.

#include <Eigen/Core>
#include <cstdint>
#include <string>

namespace gridwalk::map {

/// Integer index of a cell along x, y and z (distinct from metric points).
struct CellKey {
  int i = 0, j = 0, k = 0;
};

/// A box of cubic cells in the world frame. Cell (i, j, k) is centred at
/// origin + resolution * (i, j, k); its index is i + size.x * (j + size.y * k) (x fastest).
struct GridSpec {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  //!< centre of cell (0, 0, 0), world frame [m]
  Eigen::Vector3i size = Eigen::Vector3i::Zero();    //!< cells along x, y, z
  double resolution = 0.02;                          //!< cell edge [m]

  /// The paper's construction: round(extent / resolution) + 1 cells along each axis, the first
  /// centred at `min`, then shifted by less than half a cell so that every centre lies on
  /// OctoMap's lattice ((n + 1/2) x resolution) and the two maps can be compared cell by cell.
  /// Example: x 2.5..7.5, y -1..1, z -0.5..1.5 at 0.02 gives 251 x 101 x 101 = 2,560,451 cells.
  static GridSpec from_bounds(const Eigen::Vector3d& min, const Eigen::Vector3d& max,
                              double resolution);

  std::int64_t cell_count() const {
    return static_cast<std::int64_t>(size.x()) * size.y() * size.z();
  }
  std::int64_t index(const CellKey& c) const {
    return c.i +
           static_cast<std::int64_t>(size.x()) * (c.j + static_cast<std::int64_t>(size.y()) * c.k);
  }
  CellKey key(std::int64_t index) const;
  Eigen::Vector3d center(const CellKey& c) const {
    return origin + resolution * Eigen::Vector3d(c.i, c.j, c.k);
  }
  Eigen::Vector3d center(std::int64_t index) const { return center(key(index)); }
  /// The cell containing p; false when p is outside the grid.
  bool key_of(const Eigen::Vector3d& p, CellKey* out) const;
  Eigen::Vector3d min_corner() const { return origin.array() - 0.5 * resolution; }
  Eigen::Vector3d max_corner() const {
    return origin + resolution * (size.cast<double>().array() - 0.5).matrix();
  }
  /// "251x101x101 cells at 0.02 m".
  std::string describe() const;

  /// @throws InputError naming the field: non-positive or non-finite resolution or size, or a
  /// grid of more than `max_cells` cells (refused before anything is allocated).
  void validate(std::int64_t max_cells) const;
};

/// Parses "xmin:xmax,ymin:ymax,zmin:zmax" [m]. @throws InputError naming `option` and the text.
void parse_bounds(const std::string& option, const std::string& text, Eigen::Vector3d* min,
                  Eigen::Vector3d* max);

}  // namespace gridwalk::map
