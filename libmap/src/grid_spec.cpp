#include "gridwalk/map/grid_spec.hpp"

#include <cmath>
#include <sstream>

#include "gridwalk/core/error.hpp"

namespace gridwalk::map {

GridSpec GridSpec::from_bounds(const Eigen::Vector3d& min, const Eigen::Vector3d& max,
                               double resolution) {
  FieldErrors e;
  if (!(resolution > 0) || !std::isfinite(resolution))
    e.add("resolution", format_number(resolution), "a positive number of metres");
  static const char* kAxis[3] = {"x", "y", "z"};
  for (int a = 0; a < 3; ++a) {
    if (!std::isfinite(min[a]) || !std::isfinite(max[a]) || !(max[a] > min[a])) {
      e.add(std::string("grid ") + kAxis[a], format_number(min[a]) + ":" + format_number(max[a]),
            "min < max, finite");
    }
  }
  e.throw_if_any("bad grid");
  GridSpec g;
  g.resolution = resolution;
  for (int a = 0; a < 3; ++a) {
    const double cells = std::round((max[a] - min[a]) / resolution) + 1;
    if (cells > 2e9)
      throw InputError(std::string("grid ") + kAxis[a] + " has " + format_number(cells) + " cells");
    g.size[a] = static_cast<int>(cells);
    g.origin[a] = (std::round(min[a] / resolution - 0.5) + 0.5) * resolution;
  }
  return g;
}

CellKey GridSpec::key(std::int64_t index) const {
  CellKey c;
  c.i = static_cast<int>(index % size.x());
  index /= size.x();
  c.j = static_cast<int>(index % size.y());
  c.k = static_cast<int>(index / size.y());
  return c;
}

bool GridSpec::key_of(const Eigen::Vector3d& p, CellKey* out) const {
  const Eigen::Vector3d f = (p - origin) / resolution;
  const int i = static_cast<int>(std::floor(f.x() + 0.5)),
            j = static_cast<int>(std::floor(f.y() + 0.5)),
            k = static_cast<int>(std::floor(f.z() + 0.5));
  if (i < 0 || j < 0 || k < 0 || i >= size.x() || j >= size.y() || k >= size.z()) return false;
  *out = CellKey{i, j, k};
  return true;
}

std::string GridSpec::describe() const {
  std::ostringstream s;
  s << size.x() << "x" << size.y() << "x" << size.z() << " cells at " << resolution << " m";
  return s.str();
}

void GridSpec::validate(std::int64_t max_cells) const {
  FieldErrors e;
  if (!(resolution > 0) || !std::isfinite(resolution))
    e.add("resolution", format_number(resolution), "a positive number of metres");
  for (int a = 0; a < 3; ++a) {
    if (size[a] < 1) e.add("size", std::to_string(size[a]), ">= 1 cell on every axis");
    if (!std::isfinite(origin[a])) e.add("origin", format_number(origin[a]), "finite");
  }
  e.throw_if_any("bad grid");
  // In floating point: three axes of up to 2^31 cells overflow a 64-bit product.
  const double cells = static_cast<double>(size.x()) * size.y() * size.z();
  if (cells > static_cast<double>(max_cells)) {
    throw InputError("grid of " + describe() + " = " + format_number(cells) + " cells (" +
                     format_number(cells * 4.0 / (1 << 20)) + " MiB) exceeds the limit of " +
                     std::to_string(max_cells) + " cells");
  }
}

void parse_bounds(const std::string& option, const std::string& text, Eigen::Vector3d* min,
                  Eigen::Vector3d* max) {
  std::istringstream in(text);
  std::string part;
  int a = 0;
  bool ok = true;
  while (std::getline(in, part, ',')) {
    if (a >= 3) {
      ok = false;
      break;
    }
    const auto colon = part.find(':');
    if (colon == std::string::npos) {
      ok = false;
      break;
    }
    char* end = nullptr;
    const std::string lo = part.substr(0, colon), hi = part.substr(colon + 1);
    (*min)[a] = std::strtod(lo.c_str(), &end);
    ok = ok && end != lo.c_str() && *end == '\0';
    (*max)[a] = std::strtod(hi.c_str(), &end);
    ok = ok && end != hi.c_str() && *end == '\0';
    ++a;
  }
  if (!ok || a != 3)
    throw InputError(option + " = " + text + " (expected xmin:xmax,ymin:ymax,zmin:zmax in metres)");
}

}  // namespace gridwalk::map
