#pragma once
/// @file
/// Procedural texture: smooth value noise, so that stereo correlation has something to match on
/// every rendered surface. Deterministic for a seed; units are those of the coordinates.

#include <cstdint>

namespace gridwalk {

/// Value noise in [0, 1] on a square lattice of the given spacing, smoothstep-interpolated.
double value_noise(double u, double v, double spacing, std::uint32_t seed);

/// Three octaves of value noise (spacings s, 2 s and 5 s, weights 0.5, 0.3, 0.2) in [0, 1].
/// Octaves finer than about two `footprint`s (the size of a pixel on the surface) fade to their
/// mean, so that distant or grazing surfaces do not alias. footprint = 0 keeps every octave.
double layered_noise(double u, double v, double spacing, std::uint32_t seed,
                     double footprint = 0.0);

/// layered_noise() of one seed and spacing, set up once for many points (a renderer's surface):
/// the same noise (up to rounding: it multiplies by inverses where that divides), without
/// hashing the seed again at every point.
class LayeredNoise {
 public:
  LayeredNoise(double spacing, std::uint32_t seed);
  double operator()(double u, double v, double footprint = 0.0) const;

 private:
  double spacing_[3], inv_spacing_[3];
  std::uint32_t offset_x_[3], offset_y_[3];
};

}  // namespace gridwalk
