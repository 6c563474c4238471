#include "gridwalk/core/texture.hpp"

#include <algorithm>
#include <cmath>

namespace gridwalk {
namespace {

inline std::uint32_t hash3(std::int64_t x, std::int64_t y, std::uint32_t seed) {
  std::uint64_t h =
      static_cast<std::uint64_t>(x) * 0x9E3779B97F4A7C15ull ^
      (static_cast<std::uint64_t>(y) * 0xC2B2AE3D27D4EB4Full + seed * 0x165667B19E3779F9ull);
  h ^= h >> 29;
  h *= 0xBF58476D1CE4E5B9ull;
  h ^= h >> 32;
  return static_cast<std::uint32_t>(h);
}

inline double lattice(std::int64_t x, std::int64_t y, std::uint32_t seed) {
  return hash3(x, y, seed) * (1.0 / 4294967296.0);
}

}  // namespace

double value_noise(double u, double v, double spacing, std::uint32_t seed) {
  const double fu = u / spacing, fv = v / spacing;
  const double iu = std::floor(fu), iv = std::floor(fv);
  const double tu = fu - iu, tv = fv - iv;
  const double su = tu * tu * (3 - 2 * tu), sv = tv * tv * (3 - 2 * tv);
  const auto x = static_cast<std::int64_t>(iu), y = static_cast<std::int64_t>(iv);
  const double a = lattice(x, y, seed), b = lattice(x + 1, y, seed);
  const double c = lattice(x, y + 1, seed), d = lattice(x + 1, y + 1, seed);
  return (a + (b - a) * su) * (1 - sv) + (c + (d - c) * su) * sv;
}

double layered_noise(double u, double v, double spacing, std::uint32_t seed, double footprint) {
  static constexpr double kScale[3] = {1.0, 2.0, 5.0};
  static constexpr double kWeight[3] = {0.5, 0.3, 0.2};
  double sum = 0;
  for (int o = 0; o < 3; ++o) {
    const double s = spacing * kScale[o];
    // Full weight at 3 pixels per lattice cell and more, none at 1.5 and less.
    const double keep = footprint > 0 ? std::clamp((s / footprint - 1.5) / 1.5, 0.0, 1.0) : 1.0;
    const double n = keep > 0 ? value_noise(u, v, s, seed + 101u * o) : 0.5;
    sum += kWeight[o] * (0.5 + keep * (n - 0.5));
  }
  return sum;
}

}  // namespace gridwalk
