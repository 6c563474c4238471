#pragma once
/// @file
/// Rectified stereo pairs of textured planar layers with exactly known disparity: fixtures for
/// tests, benchmarks and the built-in demonstration.

#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "gridwalk/stereo/calibration.hpp"

namespace gridwalk::stereo {

/// A textured plane seen by a rectified pair. Its left-view disparity is linear in the left image
/// coordinates (true for any plane): d(u, v) = d0 + du * u + dv * v [px]. It covers `region` of
/// the left image minus `hole` (both in left image coordinates [px]; an empty hole is none).
struct SyntheticLayer {
  double d0 = 0, du = 0, dv = 0;
  cv::Rect2d region{-1e9, -1e9, 2e9, 2e9};
  cv::Rect2d hole;
  std::uint32_t texture_seed = 1;
  double texture_scale_px = 4.0;  //!< size of the finest texture blob [px]
};

struct SyntheticOptions {
  cv::Size size{616, 472};
  int supersampling = 3;     //!< s x s samples per pixel (area integration)
  double noise_sigma = 0.0;  //!< Gaussian image noise [grey levels]
  std::uint32_t noise_seed = 7;
};

struct SyntheticPair {
  cv::Mat1b left, right;
  cv::Mat1f disparity_px;  //!< true left-view disparity at pixel centres (+inf where no layer)
  cv::Mat1b visible;  //!< 255 where the left pixel's surface point is also seen by the right camera
};

/// Renders the layers (the nearest, i.e. largest disparity, in front). Deterministic for given
/// seeds.
SyntheticPair render_synthetic_pair(const std::vector<SyntheticLayer>& layers,
                                    const SyntheticOptions& options);

/// A plane d = d0 + du u + dv v over the whole image.
SyntheticLayer slanted_plane(double d0, double du, double dv, std::uint32_t seed);

/// The built-in demonstration: a camera 1.2 m above the floor looking along it, a 2 m x 2 m board
/// 4 m ahead with a 1.0 m x 1.2 m opening at the floor (the paper's first gate) and a wall 8 m
/// ahead, seen through the paper's HRP-2 head (616 x 472, vertical field of view 25.4 deg,
/// baseline 0.144 m).
struct DemoScene {
  StereoCalibration calibration;
  std::vector<SyntheticLayer> layers;
};
DemoScene make_demo_scene();

}  // namespace gridwalk::stereo
