#include "gridwalk/loco/movable_space.hpp"

#include <algorithm>
#include <cmath>

#include "gridwalk/core/error.hpp"

namespace gridwalk::loco {
namespace {

// Cell coordinates on the grid's lattice (they extend past the grid, where the prior applies).
struct Lattice {
  const FreeSpaceGrid& g;
  int cell(double v, int axis) const {
    return static_cast<int>(std::lround((v - g.origin[axis]) / g.resolution));
  }
  double center(int c, int axis) const { return g.origin[axis] + c * g.resolution; }
  bool free(int i, int j, int k) const {
    if (j < 0 || k < 0 || j >= g.size.y() || k >= g.size.z()) return false;
    if (center(i, 0) + 0.5 * g.resolution <= g.prior_free_below_x) return true;
    if (i < 0 || i >= g.size.x()) return false;
    const std::size_t index =
        static_cast<std::size_t>(i) +
        static_cast<std::size_t>(g.size.x()) *
            (static_cast<std::size_t>(j) + static_cast<std::size_t>(g.size.y()) * k);
    return g.free[index] != 0;
  }
};

}  // namespace

bool FreeSpaceGrid::free_at(const Eigen::Vector3d& p) const {
  const Lattice l{*this};
  return l.free(l.cell(p.x(), 0), l.cell(p.y(), 1), l.cell(p.z(), 2));
}

CellEvidence FreeSpaceGrid::evidence_at(const Eigen::Vector3d& p) const {
  const Lattice l{*this};
  const int i = l.cell(p.x(), 0), j = l.cell(p.y(), 1), k = l.cell(p.z(), 2);
  if (l.free(i, j, k)) return CellEvidence::kFree;
  if (i < 0 || j < 0 || k < 0 || i >= size.x() || j >= size.y() || k >= size.z() ||
      evidence.size() != free.size())
    return CellEvidence::kUnseen;
  return static_cast<CellEvidence>(
      evidence[static_cast<std::size_t>(i) +
               static_cast<std::size_t>(size.x()) *
                   (static_cast<std::size_t>(j) + static_cast<std::size_t>(size.y()) * k)]);
}

void FreeSpaceGrid::validate() const {
  FieldErrors e;
  if (!(resolution > 0) || !std::isfinite(resolution))
    e.add("resolution", format_number(resolution), "> 0");
  if (size.minCoeff() <= 0)
    e.add(
        "size",
        std::to_string(size.x()) + "x" + std::to_string(size.y()) + "x" + std::to_string(size.z()),
        "> 0 along each axis");
  else if (free.size() != static_cast<std::size_t>(size.x()) * size.y() * size.z())
    e.add("cells", std::to_string(free.size()), "size.x * size.y * size.z");
  else if (!evidence.empty() && evidence.size() != free.size())
    e.add("evidence", std::to_string(evidence.size()) + " cells", "none or as many as free");
  e.throw_if_any("bad free-space grid");
}

double free_height(const FreeSpaceGrid& grid, const SpaceQuery& q, double x, double y_center,
                   double width) {
  const Lattice l{grid};
  const int i = l.cell(x, 0);
  const int j0 = l.cell(y_center - 0.5 * width, 1), j1 = l.cell(y_center + 0.5 * width, 1);
  // Rows from the one holding the floor clearance up to the ceiling.
  const int k0 = l.cell(q.floor_clearance_m, 2), k1 = l.cell(q.ceiling_m, 2);
  for (int k = k0; k <= k1; ++k) {
    for (int j = j0; j <= j1; ++j) {
      if (!l.free(i, j, k)) return std::max(0.0, l.center(k, 2) - 0.5 * grid.resolution);
    }
  }
  return q.ceiling_m;
}

std::pair<double, double> free_interval(const FreeSpaceGrid& grid, const SpaceQuery& q, double x,
                                        double y_center, double height) {
  const Lattice l{grid};
  const int i = l.cell(x, 0);
  const int k0 = l.cell(q.floor_clearance_m, 2);
  const int k1 = l.cell(std::min(height, q.ceiling_m) - 1e-9, 2);
  auto column_free = [&](int j) {
    for (int k = k0; k <= k1; ++k) {
      if (!l.free(i, j, k)) return false;
    }
    return true;
  };
  const int jc = l.cell(y_center, 1);
  if (!column_free(jc)) return {y_center, y_center};
  int lo = jc, hi = jc;
  while (column_free(hi + 1)) ++hi;
  while (column_free(lo - 1)) --lo;
  return {l.center(hi, 1) + 0.5 * grid.resolution, l.center(lo, 1) - 0.5 * grid.resolution};
}

ColumnEnvelope::ColumnEnvelope(std::vector<double> ceilings, double y0, double resolution)
    : ceiling_(std::move(ceilings)), y0_(y0), resolution_(resolution) {
  const std::size_t n = ceiling_.size();
  sparse_.push_back(ceiling_);
  for (std::size_t w = 2; w <= n; w *= 2) {
    const std::vector<double>& prev = sparse_.back();
    std::vector<double> next(n - w + 1);
    for (std::size_t j = 0; j + w <= n; ++j) next[j] = std::min(prev[j], prev[j + w / 2]);
    sparse_.push_back(std::move(next));
  }
}

int ColumnEnvelope::column(double y) const {
  return static_cast<int>(std::lround((y - y0_) / resolution_));
}

double ColumnEnvelope::ceiling(int j) const {
  return j >= 0 && j < columns() ? ceiling_[static_cast<std::size_t>(j)] : 0.0;
}

double ColumnEnvelope::lowest(double y_right, double y_left) const {
  const int j0 = column(y_right), j1 = column(y_left);
  if (j0 > j1 || j0 < 0 || j1 >= columns()) return 0.0;
  const std::size_t len = static_cast<std::size_t>(j1 - j0 + 1);
  std::size_t k = 0;
  while ((std::size_t{2} << k) <= len) ++k;
  const std::vector<double>& t = sparse_[k];
  return std::min(t[static_cast<std::size_t>(j0)],
                  t[static_cast<std::size_t>(j1) + 1 - (std::size_t{1} << k)]);
}

std::pair<double, double> ColumnEnvelope::run(double y_right, double y_left, double height) const {
  const int j0 = column(y_right), j1 = column(y_left);
  if (lowest(y_right, y_left) < height) {
    const double m = 0.5 * (y_right + y_left);
    return {m, m};
  }
  int lo = j0, hi = j1;
  while (ceiling(hi + 1) >= height && hi + 1 < columns()) ++hi;
  while (ceiling(lo - 1) >= height && lo - 1 >= 0) --lo;
  return {y(hi) + 0.5 * resolution_, y(lo) - 0.5 * resolution_};
}

std::vector<std::pair<double, double>> ColumnEnvelope::runs(double height) const {
  std::vector<std::pair<double, double>> out;
  int start = -1;
  for (int j = 0; j <= columns(); ++j) {
    const bool free = j < columns() && ceiling_[static_cast<std::size_t>(j)] >= height;
    if (free && start < 0) start = j;
    if (!free && start >= 0) {
      out.emplace_back(y(j - 1) + 0.5 * resolution_, y(start) - 0.5 * resolution_);
      start = -1;
    }
  }
  return out;
}

double ColumnEnvelope::highest() const {
  return ceiling_.empty() ? 0.0 : *std::max_element(ceiling_.begin(), ceiling_.end());
}

SliceProfile::SliceProfile(const FreeSpaceGrid& grid, const SpaceQuery& q, double x_first,
                           double x_last)
    : x_first_(x_first), resolution_(grid.resolution), y0_(grid.origin.y()) {
  grid.validate();
  const Lattice l{grid};
  const int n =
      std::max(1, static_cast<int>(std::ceil((x_last - x_first) / resolution_ - 1e-9)) + 1);
  const int k0 = l.cell(q.floor_clearance_m, 2), k1 = l.cell(q.ceiling_m, 2);
  ceilings_.assign(static_cast<std::size_t>(n), std::vector<double>(grid.size.y(), q.ceiling_m));
  for (int s = 0; s < n; ++s) {
    const int i = l.cell(x(s), 0);
    std::vector<double>& c = ceilings_[static_cast<std::size_t>(s)];
    for (int j = 0; j < grid.size.y(); ++j) {
      for (int k = k0; k <= k1; ++k) {
        if (!l.free(i, j, k)) {
          c[static_cast<std::size_t>(j)] = std::max(0.0, l.center(k, 2) - 0.5 * grid.resolution);
          break;
        }
      }
    }
  }
}

int SliceProfile::slice_before(double x) const {
  return std::clamp(static_cast<int>(std::floor((x - x_first_) / resolution_ + 1e-9)), 0,
                    slices() - 1);
}

int SliceProfile::slice_after(double x) const {
  return std::clamp(static_cast<int>(std::ceil((x - x_first_) / resolution_ - 1e-9)), 0,
                    slices() - 1);
}

const ColumnEnvelope& SliceProfile::envelope(int i0, int i1) const {
  i0 = std::clamp(i0, 0, slices() - 1);
  i1 = std::clamp(i1, i0, slices() - 1);
  const auto key = std::make_pair(i0, i1);
  const auto it = envelopes_.find(key);
  if (it != envelopes_.end()) return it->second;
  std::vector<double> c = ceilings_[static_cast<std::size_t>(i0)];
  for (int i = i0 + 1; i <= i1; ++i) {
    const std::vector<double>& ci = ceilings_[static_cast<std::size_t>(i)];
    for (std::size_t j = 0; j < c.size(); ++j) c[j] = std::min(c[j], ci[j]);
  }
  return envelopes_.emplace(key, ColumnEnvelope(std::move(c), y0_, resolution_)).first->second;
}

}  // namespace gridwalk::loco
