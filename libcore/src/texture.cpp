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

// Lattice values: a 256 x 256 table of random numbers, entered at an offset that depends on the
// seed (a table read is several times cheaper than hashing every lattice point; the pattern
// repeats only every 256 lattice cells).
struct LatticeTable {
  float v[256 * 256];
  LatticeTable() {
    for (int i = 0; i < 256 * 256; ++i)
      v[i] = static_cast<float>(hash3(i & 255, i >> 8, 0x5EEDu) * (1.0 / 4294967296.0));
  }
};
const LatticeTable& table() {
  static const LatticeTable t;
  return t;
}

// Value noise at lattice coordinates (fu, fv), the seed's lattice offsets already drawn.
// floor() of a value well within the 64-bit integers, exactly, without a call into libm (the
// portable build has no SSE4.1 rounding instruction).
inline double floor_of(double x) {
  if (!(std::abs(x) < 4e18)) return std::floor(x);  // (NaN, inf, huge: as libm does)
  const double i = static_cast<double>(static_cast<std::int64_t>(x));
  return i > x ? i - 1 : i;
}

inline double value_noise_scaled(double fu, double fv, std::uint32_t offset_x,
                                 std::uint32_t offset_y, const float* t) {
  const double iu = floor_of(fu), iv = floor_of(fv);
  const double tu = fu - iu, tv = fv - iv;
  const double su = tu * tu * (3 - 2 * tu), sv = tv * tv * (3 - 2 * tv);
  const auto x = static_cast<std::uint32_t>(static_cast<std::int64_t>(iu) + offset_x);
  const auto y = static_cast<std::uint32_t>(static_cast<std::int64_t>(iv) + offset_y);
  const std::uint32_t x0 = x & 255u, x1 = (x + 1) & 255u, y0 = (y & 255u) << 8,
                      y1 = ((y + 1) & 255u) << 8;
  const double a = t[y0 | x0], b = t[y0 | x1], c = t[y1 | x0], d = t[y1 | x1];
  return (a + (b - a) * su) * (1 - sv) + (c + (d - c) * su) * sv;
}

}  // namespace

double value_noise(double u, double v, double spacing, std::uint32_t seed) {
  const std::uint32_t h = hash3(seed, 0, 0x9E37u);
  return value_noise_scaled(u / spacing, v / spacing, h & 0xFFFF, h >> 16, table().v);
}

namespace {
constexpr double kScale[3] = {1.0, 2.0, 5.0};
constexpr double kWeight[3] = {0.5, 0.3, 0.2};
}  // namespace

LayeredNoise::LayeredNoise(double spacing, std::uint32_t seed) {
  for (int o = 0; o < 3; ++o) {
    spacing_[o] = spacing * kScale[o];
    inv_spacing_[o] = 1.0 / spacing_[o];
    const std::uint32_t h = hash3(seed + 101u * o, 0, 0x9E37u);
    offset_x_[o] = h & 0xFFFF;
    offset_y_[o] = h >> 16;
  }
}

double LayeredNoise::operator()(double u, double v, double footprint) const {
  // (Multiplications by the inverses: a renderer calls this for every pixel.)
  const float* t = table().v;
  const double inv_footprint = footprint > 0 ? 1.0 / footprint : 0.0;
  double sum = 0;
  for (int o = 0; o < 3; ++o) {
    const double keep =
        footprint > 0 ? std::clamp((spacing_[o] * inv_footprint - 1.5) * (1.0 / 1.5), 0.0, 1.0)
                      : 1.0;
    const double n = keep > 0 ? value_noise_scaled(u * inv_spacing_[o], v * inv_spacing_[o],
                                                   offset_x_[o], offset_y_[o], t)
                              : 0.5;
    sum += kWeight[o] * (0.5 + keep * (n - 0.5));
  }
  return sum;
}

double layered_noise(double u, double v, double spacing, std::uint32_t seed, double footprint) {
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
