#pragma once
// The projective update's geometry, shared by both map layouts so that they label every cell
// alike, bit for bit: a cell's camera coordinates are computed in float from integer keys
// relative to a reference cell near the camera (never from where a row or a block starts), so
// the dense grid and the sparse blocks give the same codes for the same cell of the lattice.

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "gridwalk/map/grid_map.hpp"
#include "map_kernel.hpp"

namespace gridwalk::map::detail {

/// @throws InputError on an empty depth image, a camera of another size, a focal length that is
/// not positive or a pose that is not finite.
void check_depth_frame(const DepthFrame& f);

class FrameTraversal {
 public:
  /// Cell of key g (in the map's key space) is centred at lattice0 + resolution * g (world).
  /// Cells are labelled when their camera depth lies in [z_min, z_max] (z_max may be infinite).
  FrameTraversal(const DepthFrame& f, const Eigen::Vector3d& lattice0, double resolution,
                 double z_min, double z_max, double tolerance, bool simd)
      : X_CW_(f.X_WC.inverse()) {
    const PinholeCamera& c = f.camera;
    fx_ = c.fx_px, fy_ = c.fy_px, cx_ = c.cx_px, cy_ = c.cy_px;
    W_ = c.width_px, H_ = c.height_px;
    z_min_ = z_min, z_max_ = z_max;
    // The reference: the cell nearest the camera's centre.
    const Eigen::Vector3d g = (f.X_WC.translation() - lattice0) / resolution;
    for (int a = 0; a < 3; ++a) ref_[a] = static_cast<int>(std::floor(g[a] + 0.5));
    base_ = X_CW_ * (lattice0 + resolution * ref_.cast<double>());
    for (int a = 0; a < 3; ++a) step_[a] = X_CW_.linear().col(a) * resolution;
    base_f_ = base_.cast<float>();
    for (int a = 0; a < 3; ++a) step_f_[a] = step_[a].cast<float>();
    RowProjection& p = proto_;
    p.sx = step_f_[0].x(), p.sy = step_f_[0].y(), p.sz = step_f_[0].z();
    p.fx = static_cast<float>(fx_), p.fy = static_cast<float>(fy_);
    p.cx = static_cast<float>(cx_ + 0.5), p.cy = static_cast<float>(cy_ + 0.5);
    p.width = W_, p.height = H_;
    p.z_min = static_cast<float>(z_min), p.z_max = static_cast<float>(std::min(z_max, 1e30));
    p.tolerance = static_cast<float>(tolerance);
    p.depth = f.depth_m.ptr<float>();
    p.stride = f.depth_m.step1();
    avx2_ = simd && cpu_has_avx2_fma();
  }

  const Eigen::Isometry3d& X_CW() const { return X_CW_; }

  /// Codes of the cells (i, j, k), i in [i_begin, i_end], that may be in view and in the band:
  /// false when none is; otherwise codes[i - *lo] for i in [*lo, *hi] (every other cell of the
  /// row is outside, kSkip).
  bool row(int i_begin, int i_end, int j, int k, std::uint8_t* codes, int* lo_out,
           int* hi_out) const {
    const int dj = j - ref_[1], dk = k - ref_[2];
    // Double precision for the clipping (it only narrows the range; the kernel decides).
    const Eigen::Vector3d b = base_ + step_[1] * dj + step_[2] * dk;
    const Eigen::Vector3d& s = step_[0];
    double lo = i_begin - ref_[0], hi = i_end - ref_[0];
    clip(b.z() - z_min_, s.z(), &lo, &hi);
    if (std::isfinite(z_max_)) clip(z_max_ - b.z(), -s.z(), &lo, &hi);
    clip(fx_ * b.x() + (cx_ + 0.5) * b.z(), fx_ * s.x() + (cx_ + 0.5) * s.z(), &lo, &hi);
    clip(-(fx_ * b.x() + (cx_ - W_ + 0.5) * b.z()), -(fx_ * s.x() + (cx_ - W_ + 0.5) * s.z()), &lo,
         &hi);
    clip(fy_ * b.y() + (cy_ + 0.5) * b.z(), fy_ * s.y() + (cy_ + 0.5) * s.z(), &lo, &hi);
    clip(-(fy_ * b.y() + (cy_ - H_ + 0.5) * b.z()), -(fy_ * s.y() + (cy_ - H_ + 0.5) * s.z()), &lo,
         &hi);
    if (!(lo <= hi)) return false;
    // One cell of margin each way: the exact tests of the kernel decide.
    const int i0 = std::max(i_begin - ref_[0], static_cast<int>(std::floor(lo)) - 1);
    const int i1 = std::min(i_end - ref_[0], static_cast<int>(std::ceil(hi)) + 1);
    if (i0 > i1) return false;
    RowProjection p = proto_;
    // float, from integer offsets: the same operations for every layout.
    const float fj = static_cast<float>(dj), fk = static_cast<float>(dk);
    p.bx = base_f_.x() + step_f_[1].x() * fj + step_f_[2].x() * fk;
    p.by = base_f_.y() + step_f_[1].y() * fj + step_f_[2].y() * fk;
    p.bz = base_f_.z() + step_f_[1].z() * fj + step_f_[2].z() * fk;
    if (avx2_) {
      project_row_avx2(p, i0, i1, codes);
    } else {
      project_row_generic(p, i0, i1, codes);
    }
    *lo_out = i0 + ref_[0];
    *hi_out = i1 + ref_[0];
    return true;
  }

  /// Whether any cell centre of the box [lo, hi] (keys) could be in view and in the band
  /// (conservative: false only when the box lies wholly outside one bounding plane).
  bool may_see_box(const Eigen::Vector3i& lo, const Eigen::Vector3i& hi) const {
    Eigen::Vector3d corner[8];
    for (int c = 0; c < 8; ++c) {
      const Eigen::Vector3d d((c & 1 ? hi : lo).x() - ref_[0], (c & 2 ? hi : lo).y() - ref_[1],
                              (c & 4 ? hi : lo).z() - ref_[2]);
      corner[c] = base_ + step_[0] * d.x() + step_[1] * d.y() + step_[2] * d.z();
    }
    auto all_outside = [&](auto&& value) {
      for (const Eigen::Vector3d& p : corner)
        if (value(p) >= -1e-6) return false;
      return true;
    };
    if (all_outside([&](const Eigen::Vector3d& p) { return p.z() - z_min_; })) return false;
    if (std::isfinite(z_max_) &&
        all_outside([&](const Eigen::Vector3d& p) { return z_max_ - p.z(); }))
      return false;
    if (all_outside([&](const Eigen::Vector3d& p) { return fx_ * p.x() + (cx_ + 0.5) * p.z(); }))
      return false;
    if (all_outside(
            [&](const Eigen::Vector3d& p) { return -(fx_ * p.x() + (cx_ - W_ + 0.5) * p.z()); }))
      return false;
    if (all_outside([&](const Eigen::Vector3d& p) { return fy_ * p.y() + (cy_ + 0.5) * p.z(); }))
      return false;
    if (all_outside(
            [&](const Eigen::Vector3d& p) { return -(fy_ * p.y() + (cy_ - H_ + 0.5) * p.z()); }))
      return false;
    return true;
  }

 private:
  // The range of i for which a + b i >= 0 (lo, hi narrowed in place).
  static void clip(double a, double b, double* lo, double* hi) {
    if (b > 0) {
      *lo = std::max(*lo, -a / b);
    } else if (b < 0) {
      *hi = std::min(*hi, -a / b);
    } else if (a < 0) {
      *lo = 1, *hi = 0;  // never
    }
  }

  Eigen::Isometry3d X_CW_;
  double fx_ = 0, fy_ = 0, cx_ = 0, cy_ = 0, z_min_ = 0, z_max_ = 0;
  int W_ = 0, H_ = 0;
  Eigen::Vector3i ref_ = Eigen::Vector3i::Zero();
  Eigen::Vector3d base_, step_[3];
  Eigen::Vector3f base_f_, step_f_[3];
  RowProjection proto_{};
  bool avx2_ = false;
};

}  // namespace gridwalk::map::detail
