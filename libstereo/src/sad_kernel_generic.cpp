// Portable SAD kernel: the same incremental box sums as the AVX2 kernel in plain loops over the
// disparities, which the compiler vectorises for the baseline instruction set.
#include <algorithm>
#include <cstdlib>
#include <limits>

#include "sad_kernel.hpp"

namespace gridwalk::stereo::detail {
namespace {

template <typename T>
void add_row_differences(const KernelImages& im, const KernelGeometry& g, int row, int x,
                         T* column) {
  const std::uint8_t a = im.left[static_cast<std::size_t>(row) * im.left_stride + x];
  const std::uint8_t* rp = im.right_reversed + static_cast<std::size_t>(row) * im.right_stride +
                           (g.width - 1 - x + g.min_disparity);
  for (int k = 0; k < g.padded; ++k) {
    column[k] = static_cast<T>(column[k] + static_cast<T>(std::abs(int(a) - int(rp[k]))));
  }
}

template <typename T>
void update_column(const KernelImages& im, const KernelGeometry& g, int row_in, int row_out, int x,
                   T* column) {
  const std::uint8_t a_in = im.left[static_cast<std::size_t>(row_in) * im.left_stride + x];
  const std::uint8_t a_out = im.left[static_cast<std::size_t>(row_out) * im.left_stride + x];
  const int base = g.width - 1 - x + g.min_disparity;
  const std::uint8_t* r_in =
      im.right_reversed + static_cast<std::size_t>(row_in) * im.right_stride + base;
  const std::uint8_t* r_out =
      im.right_reversed + static_cast<std::size_t>(row_out) * im.right_stride + base;
  for (int k = 0; k < g.padded; ++k) {
    const T d_in = static_cast<T>(std::abs(int(a_in) - int(r_in[k])));
    const T d_out = static_cast<T>(std::abs(int(a_out) - int(r_out[k])));
    column[k] = static_cast<T>(column[k] + d_in - d_out);
  }
}

template <typename T>
void sad_rows(const KernelImages& im, const KernelGeometry& g, int y_begin, int y_end,
              const KernelOutput& out, AlignedVector<T>& column_buf,
              std::vector<std::uint32_t>& right_cost) {
  const int w = g.half;
  const int xa = g.x_begin - w;
  const int n = g.num_disparities;
  column_buf.assign(static_cast<std::size_t>(g.width) * g.padded, 0);
  T* columns = column_buf.data();
  auto column_at = [&](int x) { return columns + static_cast<std::size_t>(x) * g.padded; };

  for (int x = xa; x < g.x_end + w; ++x) {
    for (int r = y_begin - w; r <= y_begin + w; ++r) add_row_differences(im, g, r, x, column_at(x));
  }
  std::vector<T> sums(static_cast<std::size_t>(g.padded));
  std::vector<T> combined(static_cast<std::size_t>(g.padded));
  std::vector<T> row_sums(static_cast<std::size_t>(g.width) * g.padded);
  // Right-view winners, indexed by j = width - 1 - xr (contiguous in k for a fixed x).
  std::vector<std::int16_t> right_k;
  if (out.right_best) {
    right_cost.resize(static_cast<std::size_t>(g.width) + g.padded + 16);
    right_k.resize(right_cost.size());
  }
  for (int y = y_begin; y < y_end; ++y) {
    const bool update = y > y_begin;
    std::fill(sums.begin(), sums.end(), T(0));
    for (int x = xa; x <= xa + 2 * w; ++x) {
      if (update) update_column(im, g, y + w, y - w - 1, x, column_at(x));
      const T* c = column_at(x);
      for (int k = 0; k < g.padded; ++k) sums[k] = static_cast<T>(sums[k] + c[k]);
    }
    const std::size_t row = static_cast<std::size_t>(y) * g.width;
    if (out.right_best) {
      std::fill(right_cost.begin(), right_cost.end(), UINT32_MAX);
      std::fill(right_k.begin(), right_k.end(), std::int16_t{-1});
    }
    for (int x = g.x_begin; x < g.x_end; ++x) {
      if (x > g.x_begin) {
        T* c_in = column_at(x + w);
        if (update) update_column(im, g, y + w, y - w - 1, x + w, c_in);
        const T* c_out = column_at(x - w - 1);
        for (int k = 0; k < g.padded; ++k) sums[k] = static_cast<T>(sums[k] + c_in[k] - c_out[k]);
      }
      std::copy(sums.begin(), sums.end(),
                row_sums.begin() + static_cast<std::ptrdiff_t>(x) * g.padded);
    }
    for (int x = g.x_begin; x < g.x_end; ++x) {
      const T* centre = row_sums.data() + static_cast<std::size_t>(x) * g.padded;
      const T* cost_k = centre;
      if (g.shift > 0) {
        const int x_left = std::max(x - g.shift, g.x_begin);
        const T* left = row_sums.data() + static_cast<std::size_t>(x_left) * g.padded;
        const T* right = row_sums.data() +
                         static_cast<std::size_t>(std::min(x + g.shift, g.x_end - 1)) * g.padded;
        // The left-shifted window near the left edge: disparities reaching out of the image do not
        // count.
        const int k_last_left =
            x_left < g.x_full ? std::min(n - 1, x_left - w - g.min_disparity) : g.padded;
        for (int k = 0; k < g.padded; ++k) {
          const T l = k > k_last_left ? std::numeric_limits<T>::max() : left[k];
          combined[k] = std::min(centre[k], std::min(l, right[k]));
        }
        cost_k = combined.data();
      }
      // Near the left edge only d <= x - w fits in the image: the other disparities never win.
      const int k_last = std::min(n - 1, x - w - g.min_disparity);
      if (x < g.x_full) {
        if (cost_k != combined.data()) std::copy(centre, centre + g.padded, combined.begin());
        for (int k = k_last + 1; k < g.padded; ++k) combined[k] = std::numeric_limits<T>::max();
        cost_k = combined.data();
      }
      if (out.right_best) {
        const int base = g.width - 1 - x + g.min_disparity;
        for (int k = 0; k <= k_last; ++k) {
          if (cost_k[k] < right_cost[base + k]) {
            right_cost[base + k] = cost_k[k];
            right_k[base + k] = static_cast<std::int16_t>(k);
          }
        }
      }
      int best = 0;
      T best_cost = cost_k[0];
      for (int k = 1; k <= k_last; ++k) {
        if (cost_k[k] < best_cost) {
          best_cost = cost_k[k];
          best = k;
        }
      }
      if (out.cost_second) {
        T second = std::numeric_limits<T>::max();
        for (int k = 0; k <= k_last; ++k) {
          if ((k < best - 1 || k > best + 1) && cost_k[k] < second) second = cost_k[k];
        }
        out.cost_second[row + x] = second == std::numeric_limits<T>::max() ? UINT32_MAX : second;
      }
      out.best[row + x] = static_cast<std::int16_t>(best);
      out.cost[row + x] = best_cost;
      // Neighbours mirrored at the ends of the range (see KernelOutput).
      out.cost_prev[row + x] = cost_k[best > 0 ? best - 1 : std::min(best + 1, k_last)];
      out.cost_next[row + x] = cost_k[best < k_last ? best + 1 : std::max(best - 1, 0)];
    }
    if (out.right_best) {
      for (int xr = 0; xr < g.width; ++xr) out.right_best[row + xr] = right_k[g.width - 1 - xr];
    }
  }
}

}  // namespace

void sad_rows_generic(const KernelImages& images, const KernelGeometry& g, int y_begin, int y_end,
                      bool wide_costs, const KernelOutput& out, KernelScratch* scratch) {
  if (wide_costs) {
    sad_rows<std::uint32_t>(images, g, y_begin, y_end, out, scratch->column32,
                            scratch->right_cost32);
  } else {
    sad_rows<std::uint16_t>(images, g, y_begin, y_end, out, scratch->column16,
                            scratch->right_cost32);
  }
}

void classify_pixels_generic(const ClassifyRow& r, int x_begin, int x_end) {
  constexpr std::uint8_t kUniq = 6, kSharp = 5, kMin = 4, kLim = 3, kTex = 2;  // Rejection codes
  const float equi = r.equiangular ? 1.0f : 0.0f;
  const float para = 1.0f - equi;
  const float subpixel = r.subpixel ? 1.0f : 0.0f;
  const std::uint32_t* second = r.uniqueness > 0 ? r.cost_second : r.cost;
  for (int x = x_begin; x < x_end; ++x) {
    const int k = r.best[x];
    const std::uint32_t cost = r.cost[x];
    const float c0 = static_cast<float>(cost);
    const float cp = static_cast<float>(r.cost_prev[x]);
    const float cn = static_cast<float>(r.cost_next[x]);
    const float sum = cp + cn;
    // Lowest priority first: each later test overrides the earlier ones.
    std::uint8_t why = static_cast<float>(second[x]) < c0 * r.uniqueness ? kUniq : 0;
    why = (c0 > r.sharp_keep * sum) | (r.sharp_zero & (sum == 0.0f)) ? kSharp : why;
    why = cost > r.min_sad_limit ? kMin : why;
    const int last = r.limit ? std::min(r.n - 1, x - r.last_offset) : -10;
    why = ((k == 0) & r.limit) | (k == last) ? kLim : why;
    why = r.texture[x] < r.texture_threshold ? kTex : why;
    r.reason[x] = why;
    const float denom = equi * (std::max(cp, cn) - c0) + para * (sum - 2.0f * c0);
    const float ratio = (cp - cn) / (2.0f * std::max(denom, 1e-30f));
    const float delta = denom > 0.0f ? std::min(std::max(ratio, -0.5f), 0.5f) : 0.0f;
    r.disparity[x] = r.d_min + static_cast<float>(k) + subpixel * delta;
  }
}

bool cpu_has_avx2() {
#if defined(__x86_64__) || defined(__i386__)
  return __builtin_cpu_supports("avx2");
#else
  return false;
#endif
}

}  // namespace gridwalk::stereo::detail
