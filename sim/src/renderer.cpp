#include "gridwalk/sim/renderer.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "gridwalk/core/error.hpp"
#include "gridwalk/core/parallel_rows.hpp"
#include "gridwalk/core/texture.hpp"

namespace gridwalk::sim {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct Hit {
  double t = kInf;  // camera depth (the ray direction has unit camera z)
  int solid = -1;   // -1 floor, -2 nothing
  int axis = 2;     // the axis of the face's normal
};

// Slab test: entry parameter of the ray o + t d into the box, and the axis of the entry face.
inline bool ray_box(const Eigen::Vector3d& o, const Eigen::Vector3d& inv_d, const Box& b,
                    double* t_hit, int* axis) {
  double t0 = 0.0, t1 = kInf;
  int entry_axis = -1;
  for (int a = 0; a < 3; ++a) {
    double ta = (b.min[a] - o[a]) * inv_d[a];
    double tb = (b.max[a] - o[a]) * inv_d[a];
    if (ta > tb) std::swap(ta, tb);
    if (ta > t0) {
      t0 = ta;
      entry_axis = a;
    }
    t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  if (entry_axis < 0) return false;  // the camera is inside the box
  *t_hit = t0;
  *axis = entry_axis;
  return true;
}

// The image rectangle each solid can cover (the whole image when it reaches behind the camera).
std::vector<cv::Rect> solid_extents(const std::vector<Box>& solids, const Eigen::Isometry3d& X_CW,
                                    double f, double cx, double cy, int W, int H) {
  std::vector<cv::Rect> extent(solids.size());
  for (size_t i = 0; i < solids.size(); ++i) {
    const Box& b = solids[i];
    double u0 = kInf, u1 = -kInf, v0 = kInf, v1 = -kInf;
    bool behind = false;
    for (int c = 0; c < 8; ++c) {
      const Eigen::Vector3d p_W((c & 1) ? b.max.x() : b.min.x(), (c & 2) ? b.max.y() : b.min.y(),
                                (c & 4) ? b.max.z() : b.min.z());
      const Eigen::Vector3d p = X_CW * p_W;
      if (p.z() < 1e-3) {
        behind = true;
        break;
      }
      const double u = cx + f * p.x() / p.z(), v = cy + f * p.y() / p.z();
      u0 = std::min(u0, u), u1 = std::max(u1, u), v0 = std::min(v0, v), v1 = std::max(v1, v);
    }
    if (behind) {
      extent[i] = cv::Rect(0, 0, W, H);
    } else {
      const int a = std::max(0, static_cast<int>(std::floor(u0)) - 1),
                bb = std::min(W, static_cast<int>(std::ceil(u1)) + 2);
      const int c = std::max(0, static_cast<int>(std::floor(v0)) - 1),
                d = std::min(H, static_cast<int>(std::ceil(v1)) + 2);
      extent[i] = (bb > a && d > c) ? cv::Rect(a, c, bb - a, d - c) : cv::Rect();
    }
  }
  return extent;
}

// A panorama at infinity: texture by direction (the same in both cameras).
std::uint8_t sky_pixel(const LayeredNoise& sky, const Eigen::Vector3d& d, double f) {
  const double az = std::atan2(d.y(), d.x()), el = std::atan2(d.z(), d.head<2>().norm());
  const double n = sky(az, el, 1.0 / f);
  return cv::saturate_cast<std::uint8_t>(0.8 * (128.0 + 220.0 * (n - 0.5)));
}

// A surface's texture at the hit of the ray o + t d: the pixel's footprint on the surface (the
// stretch of grazing views is capped, so that the floor keeps its texture far away), shaded by
// the face's axis. `texture`: per surface (a solid's face by its axis; the floor is solid -1).
std::uint8_t surface_pixel(const std::vector<LayeredNoise>& texture, const Hit& h,
                           const Eigen::Vector3d& o, const Eigen::Vector3d& d, double f) {
  const Eigen::Vector3d p = o + h.t * d;
  const double norm = d.norm();
  const double cos_incidence = std::max(std::abs(d[h.axis]) / norm, 0.3);
  const double footprint = h.t * norm / f / cos_incidence;
  const int a1 = (h.axis + 1) % 3, a2 = (h.axis + 2) % 3;
  const double n =
      texture[3 * static_cast<std::size_t>(h.solid + 2) + static_cast<std::size_t>(h.axis)](
          p[a1], p[a2], footprint);
  const double shade = h.solid == -1 ? 0.9 : (h.axis == 0 ? 1.0 : (h.axis == 1 ? 0.85 : 1.1));
  return cv::saturate_cast<std::uint8_t>(shade * (128.0 + 220.0 * (n - 0.5)));
}

}  // namespace

PinholeCamera CameraModel::pinhole() const {
  return PinholeCamera::from_vfov(width_px, height_px, vfov_deg);
}

StereoCamera CameraModel::stereo() const {
  StereoCamera s;
  s.left = pinhole();
  s.baseline_m = baseline_m;
  return s;
}

stereo::StereoCalibration CameraModel::calibration() const {
  stereo::StereoCalibration c;
  c.image_size = cv::Size(width_px, height_px);
  const PinholeCamera p = pinhole();
  c.K_left = cv::Matx33d(p.fx_px, 0, p.cx_px, 0, p.fy_px, p.cy_px, 0, 0, 1);
  c.K_right = c.K_left;
  c.T = cv::Vec3d(-baseline_m, 0, 0);
  return c;
}

void CameraModel::validate() const {
  FieldErrors e;
  if (width_px < 16 || width_px > 16384) e.add("width", std::to_string(width_px), "16 to 16384 px");
  if (height_px < 16 || height_px > 16384)
    e.add("height", std::to_string(height_px), "16 to 16384 px");
  if (!(vfov_deg > 1 && vfov_deg < 170)) e.add("vfov_deg", format_number(vfov_deg), "1 to 170");
  if (!(baseline_m > 0 && baseline_m < 10))
    e.add("baseline_m", format_number(baseline_m), "0 to 10");
  e.throw_if_any("bad camera");
}

Eigen::Isometry3d camera_pose(const Eigen::Vector3d& position, double yaw, double pitch_down) {
  Eigen::Matrix3d R0;  // columns: camera x, y, z in the world when looking along +x
  R0 << 0, 0, 1,       //
      -1, 0, 0,        //
      0, -1, 0;
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() * R0 *
               Eigen::AngleAxisd(-pitch_down, Eigen::Vector3d::UnitX())
                   .toRotationMatrix();  // +x rotation tilts up
  X.translation() = position;
  return X;
}

Renderer::Renderer(const Scene& scene, const CameraModel& camera, const RenderOptions& options)
    : scene_(scene), solids_(scene.solids()), camera_(camera), options_(options) {
  camera_.validate();
  FieldErrors e;
  if (!(options.noise_sigma >= 0 && options.noise_sigma < 100))
    e.add("noise_sigma", format_number(options.noise_sigma), "0 to 100");
  if (!(options.texture_scale_m > 0))
    e.add("texture_scale_m", format_number(options.texture_scale_m), "> 0");
  if (!(options.sky_texture_rad > 0))
    e.add("sky_texture_rad", format_number(options.sky_texture_rad), "> 0");
  if (options.threads < 1 || options.threads > 64)
    e.add("threads", std::to_string(options.threads), "1 to 64");
  e.throw_if_any("bad render options");
}

void Renderer::render_view(const Eigen::Isometry3d& X_WC, cv::Mat1b* image,
                           cv::Mat1f* depth_m) const {
  const int W = camera_.width_px, H = camera_.height_px;
  const PinholeCamera pin = camera_.pinhole();
  const double f = pin.fx_px, cx = pin.cx_px, cy = pin.cy_px;
  image->create(H, W);
  depth_m->create(H, W);
  const Eigen::Matrix3d R = X_WC.linear();
  const Eigen::Vector3d o = X_WC.translation();
  const std::vector<cv::Rect> extent = solid_extents(solids_, X_WC.inverse(), f, cx, cy, W, H);
  const double scale = options_.texture_scale_m;
  const std::uint32_t seed = scene_.texture_seed;
  // The texture of each surface (a solid's face by its axis; the floor is solid -1), set up once.
  std::vector<LayeredNoise> texture;
  texture.reserve(3 * (solids_.size() + 2));
  for (std::size_t i = 0; i < solids_.size() + 2; ++i)
    for (std::uint32_t axis = 0; axis < 3; ++axis)
      texture.emplace_back(scale, seed * 7919u + static_cast<std::uint32_t>(i) * 131u + axis);
  const LayeredNoise sky(options_.sky_texture_rad, seed * 7919u + 17u);
  const bool textured_sky = options_.textured_sky || scene_.sky == Sky::kTextured;
  auto rows = [&](int y_begin, int y_end) {
    std::vector<Hit> hits(W);
    std::vector<Eigen::Vector3d> dirs(W), inv_dirs(W);
    for (int y = y_begin; y < y_end; ++y) {
      // Ray directions with unit camera z, so that the hit parameter is the depth.
      const Eigen::Vector3d d0 = R * Eigen::Vector3d(-cx / f, (y - cy) / f, 1.0);
      const Eigen::Vector3d step = R.col(0) / f;
      for (int x = 0; x < W; ++x) {
        dirs[x] = d0 + x * step;
        inv_dirs[x] = dirs[x].cwiseInverse();
        hits[x] = Hit{kInf, -2, 2};
        if (scene_.floor && dirs[x].z() < 0 && o.z() > 0)
          hits[x] = Hit{-o.z() / dirs[x].z(), -1, 2};
      }
      for (size_t i = 0; i < solids_.size(); ++i) {
        const cv::Rect& r = extent[i];
        if (y < r.y || y >= r.y + r.height) continue;
        for (int x = r.x; x < r.x + r.width; ++x) {
          double t;
          int axis;
          if (ray_box(o, inv_dirs[x], solids_[i], &t, &axis) && t < hits[x].t)
            hits[x] = Hit{t, static_cast<int>(i), axis};
        }
      }
      std::uint8_t* img = (*image)[y];
      float* dep = (*depth_m)[y];
      for (int x = 0; x < W; ++x) {
        const Hit& h = hits[x];
        if (h.solid == -2) {
          dep[x] = std::numeric_limits<float>::infinity();
          img[x] = textured_sky ? sky_pixel(sky, dirs[x], f) : 96;  // plain: nothing to match
          continue;
        }
        img[x] = surface_pixel(texture, h, o, dirs[x], f);
        dep[x] = static_cast<float>(h.t);
      }
    }
  };
  parallel_rows(H, options_.threads, rows);
}

void Renderer::add_noise(cv::Mat1b* image, std::uint64_t seed) const {
  if (options_.noise_sigma <= 0) return;
  cv::RNG rng(seed);
  cv::Mat1f noise(image->size());
  rng.fill(noise, cv::RNG::NORMAL, 0.0, options_.noise_sigma);
  cv::Mat1f sum;
  image->convertTo(sum, CV_32F);
  sum += noise;
  sum.convertTo(*image, CV_8U);  // rounds and saturates
}

cv::Mat3b Renderer::render_snapshot(const Eigen::Isometry3d& X_WC,
                                    const std::vector<OrientedBox>& boxes,
                                    double scene_alpha) const {
  if (!(scene_alpha >= 0 && scene_alpha <= 1))
    throw InputError("snapshot: scene_alpha = " + format_number(scene_alpha) + " (0 to 1)");
  const int W = camera_.width_px, H = camera_.height_px;
  const PinholeCamera pin = camera_.pinhole();
  const double f = pin.fx_px, cx = pin.cx_px, cy = pin.cy_px;
  cv::Mat3b image(H, W);
  const Eigen::Matrix3d R = X_WC.linear();
  const Eigen::Vector3d o = X_WC.translation();
  const Eigen::Vector3d light = Eigen::Vector3d(-0.3, -0.5, 1.0).normalized();
  const Eigen::Vector3d sky(235, 225, 215);  // BGR
  // The boxes in their own frames: ray origin and the box's axes.
  std::vector<Eigen::Isometry3d> X_BW(boxes.size());
  std::vector<Box> local(boxes.size());
  for (size_t i = 0; i < boxes.size(); ++i) {
    X_BW[i] = boxes[i].X_WB.inverse();
    local[i] = Box{-boxes[i].half_size, boxes[i].half_size};
  }
  auto lambert = [&](const Eigen::Vector3d& normal, const Eigen::Vector3d& bgr) {
    const double k = 0.55 + 0.45 * std::abs(normal.dot(light));
    return Eigen::Vector3d(k * bgr);
  };
  auto rows = [&](int y_begin, int y_end) {
    for (int y = y_begin; y < y_end; ++y) {
      for (int x = 0; x < W; ++x) {
        const Eigen::Vector3d d = R * Eigen::Vector3d((x - cx) / f, (y - cy) / f, 1.0);
        const Eigen::Vector3d inv_d = d.cwiseInverse();
        // The nearest opaque surface: the floor or a box.
        double t_opaque = kInf;
        Eigen::Vector3d colour = sky;
        if (scene_.floor && d.z() < 0 && o.z() > 0) {
          t_opaque = -o.z() / d.z();
          const Eigen::Vector3d p = o + t_opaque * d;
          const bool odd =
              (static_cast<long>(std::floor(p.x())) + static_cast<long>(std::floor(p.y()))) & 1L;
          colour = odd ? Eigen::Vector3d(175, 180, 185) : Eigen::Vector3d(205, 210, 215);
        }
        for (size_t i = 0; i < boxes.size(); ++i) {
          const Eigen::Vector3d ob = X_BW[i] * o;
          const Eigen::Vector3d db = X_BW[i].linear() * d;
          double t;
          int axis;
          if (ray_box(ob, db.cwiseInverse(), local[i], &t, &axis) && t < t_opaque) {
            t_opaque = t;
            const Eigen::Vector3d n = boxes[i].X_WB.linear().col(axis);
            const cv::Vec3b& c = boxes[i].bgr;
            colour = lambert(n, Eigen::Vector3d(c[0], c[1], c[2]));
          }
        }
        // The scene's solids in front of it, see-through: composited far to near.
        std::vector<std::pair<double, int>> layers;
        for (size_t i = 0; i < solids_.size(); ++i) {
          double t;
          int axis;
          if (ray_box(o, inv_d, solids_[i], &t, &axis) && t < t_opaque)
            layers.emplace_back(t, axis);
        }
        std::sort(layers.begin(), layers.end(),
                  [](const auto& a, const auto& b) { return a.first > b.first; });
        for (const auto& [t, axis] : layers) {
          Eigen::Vector3d n = Eigen::Vector3d::Zero();
          n[axis] = 1;
          const Eigen::Vector3d board = lambert(n, Eigen::Vector3d(190, 140, 90));
          colour = scene_alpha * board + (1 - scene_alpha) * colour;
        }
        image(y, x) = cv::Vec3b(cv::saturate_cast<std::uint8_t>(colour[0]),
                                cv::saturate_cast<std::uint8_t>(colour[1]),
                                cv::saturate_cast<std::uint8_t>(colour[2]));
      }
    }
  };
  parallel_rows(H, options_.threads, rows);
  return image;
}

RenderedFrame Renderer::render_stereo(const Eigen::Isometry3d& X_WC, std::uint64_t frame) const {
  RenderedFrame out;
  render_view(X_WC, &out.left, &out.depth_m);
  cv::Mat1f right_depth;
  const Eigen::Isometry3d X_WR = X_WC * Eigen::Translation3d(camera_.baseline_m, 0, 0);
  render_view(X_WR, &out.right, &right_depth);
  const std::uint64_t base =
      (static_cast<std::uint64_t>(options_.noise_seed) << 32) ^ (frame * 0x9E3779B97F4A7C15ull);
  add_noise(&out.left, base);
  add_noise(&out.right, base ^ 0xD1B54A32D192ED03ull);
  return out;
}

}  // namespace gridwalk::sim
