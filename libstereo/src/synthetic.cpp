#include "gridwalk/stereo/synthetic.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "gridwalk/core/error.hpp"
#include "gridwalk/core/texture.hpp"

namespace gridwalk::stereo {
namespace {

double texture(const SyntheticLayer& layer, double u, double v) {
  return 128.0 + 220.0 * (layered_noise(u, v, layer.texture_scale_px, layer.texture_seed) - 0.5);
}

bool covers(const SyntheticLayer& layer, double u, double v) {
  if (!layer.region.contains(cv::Point2d(u, v))) return false;
  return layer.hole.area() <= 0 || !layer.hole.contains(cv::Point2d(u, v));
}

double disparity_at(const SyntheticLayer& l, double u, double v) {
  return l.d0 + l.du * u + l.dv * v;
}

// The layer seen at left coordinates (u, v): the one with the largest disparity; -1 when none.
int front_layer_left(const std::vector<SyntheticLayer>& layers, double u, double v) {
  int best = -1;
  double best_d = -std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < layers.size(); ++i) {
    if (!covers(layers[i], u, v)) continue;
    const double d = disparity_at(layers[i], u, v);
    if (d > best_d) {
      best_d = d;
      best = static_cast<int>(i);
    }
  }
  return best;
}

// The layer seen at right coordinates (ur, v) and the left coordinate u of that surface point.
int front_layer_right(const std::vector<SyntheticLayer>& layers, double ur, double v,
                      double* u_out) {
  int best = -1;
  double best_d = -std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < layers.size(); ++i) {
    const SyntheticLayer& l = layers[i];
    // ur = u - d(u, v)  =>  u = (ur + d0 + dv v) / (1 - du)
    const double u = (ur + l.d0 + l.dv * v) / (1.0 - l.du);
    if (!covers(l, u, v)) continue;
    const double d = disparity_at(l, u, v);
    if (d > best_d) {
      best_d = d;
      best = static_cast<int>(i);
      *u_out = u;
    }
  }
  return best;
}

}  // namespace

SyntheticPair render_synthetic_pair(const std::vector<SyntheticLayer>& layers,
                                    const SyntheticOptions& o) {
  FieldErrors e;
  if (o.size.width < 1 || o.size.height < 1)
    e.add("size", std::to_string(o.size.width) + "x" + std::to_string(o.size.height), "positive");
  if (o.supersampling < 1 || o.supersampling > 16)
    e.add("supersampling", std::to_string(o.supersampling), "1 to 16");
  if (!(o.noise_sigma >= 0)) e.add("noise_sigma", format_number(o.noise_sigma), ">= 0");
  for (const SyntheticLayer& l : layers) {
    if (!(l.du < 0.9)) e.add("du", format_number(l.du), "< 0.9");
    if (!(l.texture_scale_px > 0))
      e.add("texture_scale_px", format_number(l.texture_scale_px), "> 0");
  }
  e.throw_if_any("bad synthetic stereo options");

  const int W = o.size.width, H = o.size.height, s = o.supersampling;
  SyntheticPair p;
  cv::Mat1f left(H, W, 0.0f), right(H, W, 0.0f);
  p.disparity_px.create(H, W);
  p.visible.create(H, W);
  const double inv = 1.0 / (s * s);
  for (int y = 0; y < H; ++y) {
    for (int x = 0; x < W; ++x) {
      double sum_l = 0, sum_r = 0;
      for (int j = 0; j < s; ++j) {
        const double v = y + (j + 0.5) / s - 0.5;
        for (int i = 0; i < s; ++i) {
          const double u = x + (i + 0.5) / s - 0.5;
          const int ll = front_layer_left(layers, u, v);
          sum_l += ll >= 0 ? texture(layers[ll], u, v) : 0.0;
          double ul = 0;
          const int lr = front_layer_right(layers, u, v, &ul);
          sum_r += lr >= 0 ? texture(layers[lr], ul, v) : 0.0;
        }
      }
      left(y, x) = static_cast<float>(sum_l * inv);
      right(y, x) = static_cast<float>(sum_r * inv);
      const int l = front_layer_left(layers, x, y);
      if (l < 0) {
        p.disparity_px(y, x) = std::numeric_limits<float>::infinity();
        p.visible(y, x) = 0;
        continue;
      }
      const double d = disparity_at(layers[l], x, y);
      p.disparity_px(y, x) = static_cast<float>(d);
      double u_back = 0;
      const int seen = front_layer_right(layers, x - d, y, &u_back);
      p.visible(y, x) = (seen == l && std::abs(u_back - x) < 1e-6 && x - d >= 0) ? 255 : 0;
    }
  }
  if (o.noise_sigma > 0) {
    std::mt19937 rng(o.noise_seed);
    std::normal_distribution<float> noise(0.0f, static_cast<float>(o.noise_sigma));
    for (int y = 0; y < H; ++y) {
      for (int x = 0; x < W; ++x) {
        left(y, x) += noise(rng);
        right(y, x) += noise(rng);
      }
    }
  }
  left.convertTo(p.left, CV_8U);  // rounds and saturates
  right.convertTo(p.right, CV_8U);
  return p;
}

SyntheticLayer slanted_plane(double d0, double du, double dv, std::uint32_t seed) {
  SyntheticLayer l;
  l.d0 = d0;
  l.du = du;
  l.dv = dv;
  l.texture_seed = seed;
  return l;
}

DemoScene make_demo_scene() {
  DemoScene scene;
  StereoCalibration& c = scene.calibration;
  c.image_size = cv::Size(616, 472);
  const double fov_v = 25.4 * M_PI / 180.0;
  const double f = 0.5 * c.image_size.height / std::tan(0.5 * fov_v);
  const double cx = 0.5 * (c.image_size.width - 1), cy = 0.5 * (c.image_size.height - 1);
  const double baseline = 0.144;
  c.K_left = cv::Matx33d(f, 0, cx, 0, f, cy, 0, 0, 1);
  c.K_right = c.K_left;
  c.T = cv::Vec3d(-baseline, 0, 0);
  const double camera_height = 1.2;
  const double fb = f * baseline;
  // Camera frame: x right, y down, z forward; the floor is y = +camera_height.
  auto image_rect = [&](double x0, double x1, double y0, double y1, double z) {
    const double u0 = cx + f * x0 / z, u1 = cx + f * x1 / z;
    const double v0 = cy + f * y0 / z, v1 = cy + f * y1 / z;
    return cv::Rect2d(u0, v0, u1 - u0, v1 - v0);
  };
  SyntheticLayer floor;  // d = B (v - cy) / h, below the horizon only
  floor.d0 = -baseline * cy / camera_height;
  floor.dv = baseline / camera_height;
  floor.region = cv::Rect2d(-1e4, cy + 1e-9, 2e4, 1e4);
  floor.texture_seed = 11;
  SyntheticLayer wall;  // 8 m ahead
  wall.d0 = fb / 8.0;
  wall.region = image_rect(-6, 6, camera_height - 4, camera_height, 8.0);
  wall.texture_seed = 23;
  wall.texture_scale_px = 3.0;
  SyntheticLayer board;  // 4 m ahead, 2 m x 2 m, opening 1.0 m x 1.2 m at the floor
  board.d0 = fb / 4.0;
  board.region = image_rect(-1.0, 1.0, camera_height - 2.0, camera_height, 4.0);
  board.hole = image_rect(-0.5, 0.5, camera_height - 1.2, camera_height + 0.01, 4.0);
  board.texture_seed = 37;
  scene.layers = {floor, wall, board};
  return scene;
}

}  // namespace gridwalk::stereo
