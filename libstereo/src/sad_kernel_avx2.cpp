// AVX2 SAD kernel, 16-bit costs, 16 disparities per vector. Compiled with -mavx2 and only
// called after cpu_has_avx2().
#include <immintrin.h>

#include <algorithm>
#include <cstring>

#include "sad_kernel.hpp"

namespace gridwalk::stereo::detail {
namespace {

inline __m256i absdiff_widened(__m128i a, const std::uint8_t* p) {
  const __m128i b = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p));
  const __m128i d = _mm_or_si128(_mm_subs_epu8(a, b), _mm_subs_epu8(b, a));
  return _mm256_cvtepu8_epi16(d);
}

// Adds one image row's differences to the column sums of columns [xa, xb].
void accumulate_row(const KernelImages& im, const KernelGeometry& g, int row, int xa, int xb,
                    std::uint16_t* columns) {
  const std::uint8_t* lrow = im.left + static_cast<std::size_t>(row) * im.left_stride;
  const std::uint8_t* rrow = im.right_reversed + static_cast<std::size_t>(row) * im.right_stride;
  const int chunks = g.padded / 16;
  for (int x = xa; x <= xb; ++x) {
    const __m128i a = _mm_set1_epi8(static_cast<char>(lrow[x]));
    const std::uint8_t* rp = rrow + (g.width - 1 - x + g.min_disparity);
    __m256i* cs = reinterpret_cast<__m256i*>(columns + static_cast<std::size_t>(x) * g.padded);
    for (int c = 0; c < chunks; ++c) {
      __m256i v = _mm256_loadu_si256(cs + c);
      v = _mm256_add_epi16(v, absdiff_widened(a, rp + 16 * c));
      _mm256_storeu_si256(cs + c, v);
    }
  }
}

// Smallest of 16 unsigned 16-bit lanes.
inline int horizontal_min(__m256i v) {
  const __m128i m = _mm_min_epu16(_mm256_castsi256_si128(v), _mm256_extracti128_si256(v, 1));
  return _mm_extract_epi16(_mm_minpos_epu16(m), 0);
}

}  // namespace

void sad_rows_avx2(const KernelImages& im, const KernelGeometry& g, int y_begin, int y_end,
                   const KernelOutput& out, KernelScratch* scratch) {
  const int w = g.half;
  const int chunks = g.padded / 16;
  const int xa = g.x_begin - w;
  const int xb = g.x_end - 1 + w;
  const std::size_t stride = static_cast<std::size_t>(g.padded);
  scratch->column16.assign(static_cast<std::size_t>(g.width) * stride + 16, 0);
  scratch->row16.resize(static_cast<std::size_t>(g.width) * stride + 16);
  std::uint16_t* columns = scratch->column16.data();
  std::uint16_t* row_sums = scratch->row16.data();
  const bool right_view = out.right_best != nullptr;
  if (right_view) {
    scratch->right_cost16.resize(static_cast<std::size_t>(g.width) + stride + 32);
    scratch->right_idx16.resize(scratch->right_cost16.size());
  }
  std::uint16_t* right_cost = scratch->right_cost16.data();
  std::uint16_t* right_idx = scratch->right_idx16.data();

  for (int r = y_begin - w; r <= y_begin + w; ++r) accumulate_row(im, g, r, xa, xb, columns);

  alignas(32) std::uint16_t combined[1024 + 16];
  alignas(32) std::uint16_t pad_mask[16];
  // Lanes past N hold padding: forced to the largest cost so they never win.
  for (int i = 0; i < 16; ++i) pad_mask[i] = (g.padded - 16 + i) >= g.num_disparities ? 0xFFFF : 0;
  const __m256i pad = _mm256_load_si256(reinterpret_cast<const __m256i*>(pad_mask));
  const __m256i lane_ramp = _mm256_setr_epi16(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  const __m256i sixteen = _mm256_set1_epi16(16);
  const __m256i all_ones = _mm256_set1_epi16(-1);
  __m256i* C = reinterpret_cast<__m256i*>(combined);

  for (int y = y_begin; y < y_end; ++y) {
    const bool update = y > y_begin;
    const int row_in = y + w;
    const int row_out = std::max(y - w - 1, 0);
    const std::uint8_t* lin = im.left + static_cast<std::size_t>(row_in) * im.left_stride;
    const std::uint8_t* rin =
        im.right_reversed + static_cast<std::size_t>(row_in) * im.right_stride;
    const std::uint8_t* lout = im.left + static_cast<std::size_t>(row_out) * im.left_stride;
    const std::uint8_t* rout =
        im.right_reversed + static_cast<std::size_t>(row_out) * im.right_stride;

    // Brings column x up to row y (one row in, one out).
    auto update_column = [&](int x, int c, __m256i v) {
      const int base = g.width - 1 - x + g.min_disparity + 16 * c;
      const __m128i a_in = _mm_set1_epi8(static_cast<char>(lin[x]));
      const __m128i a_out = _mm_set1_epi8(static_cast<char>(lout[x]));
      v = _mm256_add_epi16(v, absdiff_widened(a_in, rin + base));
      return _mm256_sub_epi16(v, absdiff_widened(a_out, rout + base));
    };

    // Pass 1: window sums of every output column, sliding along the row.
    {
      __m256i* S =
          reinterpret_cast<__m256i*>(row_sums + static_cast<std::size_t>(g.x_begin) * stride);
      for (int c = 0; c < chunks; ++c) S[c] = _mm256_setzero_si256();
      for (int x = xa; x <= xa + 2 * w; ++x) {
        __m256i* cs = reinterpret_cast<__m256i*>(columns + static_cast<std::size_t>(x) * stride);
        for (int c = 0; c < chunks; ++c) {
          __m256i v = _mm256_loadu_si256(cs + c);
          if (update) {
            v = update_column(x, c, v);
            _mm256_storeu_si256(cs + c, v);
          }
          S[c] = _mm256_add_epi16(S[c], v);
        }
      }
      for (int x = g.x_begin + 1; x < g.x_end; ++x) {
        const __m256i* prev =
            reinterpret_cast<const __m256i*>(row_sums + static_cast<std::size_t>(x - 1) * stride);
        __m256i* cur = reinterpret_cast<__m256i*>(row_sums + static_cast<std::size_t>(x) * stride);
        __m256i* cs_in =
            reinterpret_cast<__m256i*>(columns + static_cast<std::size_t>(x + w) * stride);
        const __m256i* cs_out = reinterpret_cast<const __m256i*>(
            columns + static_cast<std::size_t>(x - w - 1) * stride);
        for (int c = 0; c < chunks; ++c) {
          __m256i v = _mm256_loadu_si256(cs_in + c);
          if (update) {
            v = update_column(x + w, c, v);
            _mm256_storeu_si256(cs_in + c, v);
          }
          cur[c] = _mm256_sub_epi16(_mm256_add_epi16(prev[c], v), _mm256_loadu_si256(cs_out + c));
        }
      }
    }

    // Pass 2: per pixel, the cost of every disparity (the best of the shifted windows), its
    // minimum, and the right view's winners.
    if (right_view) {
      std::fill(right_cost, right_cost + scratch->right_cost16.size(), std::uint16_t{0xFFFF});
      std::fill(right_idx, right_idx + scratch->right_idx16.size(), std::uint16_t{0xFFFF});
    }
    const std::size_t row = static_cast<std::size_t>(y) * g.width;
    for (int x = g.x_begin; x < g.x_end; ++x) {
      const __m256i* centre =
          reinterpret_cast<const __m256i*>(row_sums + static_cast<std::size_t>(x) * stride);
      const __m256i* left = reinterpret_cast<const __m256i*>(
          row_sums + static_cast<std::size_t>(std::max(x - g.shift, g.x_begin)) * stride);
      const __m256i* right = reinterpret_cast<const __m256i*>(
          row_sums + static_cast<std::size_t>(std::min(x + g.shift, g.x_end - 1)) * stride);
      const int base = g.width - 1 - x + g.min_disparity;
      // The left-shifted window near the left edge: its disparities that reach out of the image
      // do not count.
      const int x_left = std::max(x - g.shift, g.x_begin);
      const bool partial_left = g.shift > 0 && x_left < g.x_full;
      const __m256i k_last_left_v = _mm256_set1_epi16(
          static_cast<short>(std::min(g.num_disparities - 1, x_left - g.half - g.min_disparity)));
      // Near the left edge only d <= x - w fits in the image: the other lanes never win.
      const int k_last = std::min(g.num_disparities - 1, x - g.half - g.min_disparity);
      const bool partial = x < g.x_full;
      const __m256i k_last_v = _mm256_set1_epi16(static_cast<short>(k_last));
      __m256i vmin = all_ones;
      __m256i vidx = _mm256_setzero_si256();
      __m256i idx = lane_ramp;
      for (int c = 0; c < chunks; ++c) {
        __m256i s = centre[c];
        if (g.shift > 0) {
          __m256i l = left[c];
          if (partial_left) l = _mm256_or_si256(l, _mm256_cmpgt_epi16(idx, k_last_left_v));
          s = _mm256_min_epu16(s, _mm256_min_epu16(l, right[c]));
        }
        if (c == chunks - 1) s = _mm256_or_si256(s, pad);
        if (partial) s = _mm256_or_si256(s, _mm256_cmpgt_epi16(idx, k_last_v));
        C[c] = s;
        const __m256i m = _mm256_min_epu16(vmin, s);
        const __m256i keep = _mm256_cmpeq_epi16(m, vmin);
        vidx = _mm256_blendv_epi8(idx, vidx, keep);
        vmin = m;
        if (right_view) {
          __m256i* rc = reinterpret_cast<__m256i*>(right_cost + base + 16 * c);
          __m256i* ri = reinterpret_cast<__m256i*>(right_idx + base + 16 * c);
          const __m256i old_cost = _mm256_loadu_si256(rc);
          const __m256i new_cost = _mm256_min_epu16(old_cost, s);
          const __m256i keep_old = _mm256_cmpeq_epi16(new_cost, old_cost);
          _mm256_storeu_si256(ri, _mm256_blendv_epi8(idx, _mm256_loadu_si256(ri), keep_old));
          _mm256_storeu_si256(rc, new_cost);
        }
        idx = _mm256_add_epi16(idx, sixteen);
      }
      const int min_cost = horizontal_min(vmin);
      // The smallest k among the lanes that hold the minimum (each lane already keeps its first).
      const __m256i is_min =
          _mm256_cmpeq_epi16(vmin, _mm256_set1_epi16(static_cast<short>(min_cost)));
      const int k = horizontal_min(_mm256_or_si256(vidx, _mm256_andnot_si256(is_min, all_ones)));
      if (out.cost_second) {
        const __m256i lo = _mm256_set1_epi16(static_cast<short>(k - 2));
        const __m256i hi = _mm256_set1_epi16(static_cast<short>(k + 2));
        __m256i second = all_ones;
        idx = lane_ramp;
        for (int c = 0; c < chunks; ++c) {
          const __m256i near =
              _mm256_and_si256(_mm256_cmpgt_epi16(idx, lo), _mm256_cmpgt_epi16(hi, idx));
          second = _mm256_min_epu16(second, _mm256_or_si256(C[c], near));
          idx = _mm256_add_epi16(idx, sixteen);
        }
        const int s2 = horizontal_min(second);
        out.cost_second[row + x] = s2 == 0xFFFF ? UINT32_MAX : static_cast<std::uint32_t>(s2);
      }
      out.best[row + x] = static_cast<std::int16_t>(k);
      out.cost[row + x] = static_cast<std::uint32_t>(min_cost);
      // Neighbours mirrored at the ends of the range (see KernelOutput).
      const int kp = k > 0 ? k - 1 : std::min(k + 1, k_last);
      const int kn = k < k_last ? k + 1 : std::max(k - 1, 0);
      out.cost_prev[row + x] = combined[kp];
      out.cost_next[row + x] = combined[kn];
    }
    if (right_view) {
      for (int xr = 0; xr < g.width; ++xr) {
        out.right_best[row + xr] = static_cast<std::int16_t>(right_idx[g.width - 1 - xr]);
      }
    }
  }
}

void classify_pixels_avx2(const ClassifyRow& r, int x_begin, int x_end) {
  const __m256 uniqueness = _mm256_set1_ps(r.uniqueness);
  const __m256 sharp_keep = _mm256_set1_ps(r.sharp_keep);
  const __m256 sharp_zero = _mm256_castsi256_ps(_mm256_set1_epi32(r.sharp_zero ? -1 : 0));
  const __m256i min_sad_limit =
      _mm256_set1_epi32(static_cast<int>(std::min<std::uint32_t>(r.min_sad_limit, 0x7FFFFFFF)));
  const __m256i first = _mm256_set1_epi32(r.limit ? 0 : -10);
  const __m256i n_last = _mm256_set1_epi32(r.limit ? r.n - 1 : -10);
  const __m256i last_offset = _mm256_set1_epi32(r.limit ? r.last_offset : 1 << 30);
  const __m256i ramp8 = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  const __m256 texture_threshold = _mm256_set1_ps(r.texture_threshold);
  const __m256 equi = _mm256_set1_ps(r.equiangular ? 1.0f : 0.0f);
  const __m256 para = _mm256_set1_ps(r.equiangular ? 0.0f : 1.0f);
  const __m256 subpixel = _mm256_set1_ps(r.subpixel ? 1.0f : 0.0f);
  const __m256 d_min = _mm256_set1_ps(r.d_min);
  const __m256 zero = _mm256_setzero_ps(), two = _mm256_set1_ps(2.0f),
               tiny = _mm256_set1_ps(1e-30f);
  const __m256 half = _mm256_set1_ps(0.5f), minus_half = _mm256_set1_ps(-0.5f);
  const __m256 huge = _mm256_set1_ps(4294967296.0f);
  const std::uint32_t* second_row = r.uniqueness > 0 ? r.cost_second : r.cost;
  auto code = [](int c) { return _mm256_set1_epi32(c); };
  int x = x_begin;
  for (; x + 8 <= x_end; x += 8) {
    const __m256i k =
        _mm256_cvtepi16_epi32(_mm_loadu_si128(reinterpret_cast<const __m128i*>(r.best + x)));
    const __m256i cost = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(r.cost + x));
    const __m256 c0 = _mm256_cvtepi32_ps(cost);
    const __m256 cp =
        _mm256_cvtepi32_ps(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(r.cost_prev + x)));
    const __m256 cn =
        _mm256_cvtepi32_ps(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(r.cost_next + x)));
    const __m256i second_i = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(second_row + x));
    // Values of 2^31 and above (UINT32_MAX = none) read as negative: make them huge instead.
    const __m256 second =
        _mm256_blendv_ps(_mm256_cvtepi32_ps(second_i), huge, _mm256_castsi256_ps(second_i));
    const __m256 sum = _mm256_add_ps(cp, cn);
    __m256i why = _mm256_setzero_si256();
    why = _mm256_blendv_epi8(
        why, code(6),
        _mm256_castps_si256(_mm256_cmp_ps(second, _mm256_mul_ps(c0, uniqueness), _CMP_LT_OQ)));
    const __m256 sharp =
        _mm256_or_ps(_mm256_cmp_ps(c0, _mm256_mul_ps(sharp_keep, sum), _CMP_GT_OQ),
                     _mm256_and_ps(sharp_zero, _mm256_cmp_ps(sum, zero, _CMP_EQ_OQ)));
    why = _mm256_blendv_epi8(why, code(5), _mm256_castps_si256(sharp));
    why = _mm256_blendv_epi8(why, code(4), _mm256_cmpgt_epi32(cost, min_sad_limit));
    const __m256i last = _mm256_min_epi32(
        n_last, _mm256_sub_epi32(_mm256_add_epi32(_mm256_set1_epi32(x), ramp8), last_offset));
    why = _mm256_blendv_epi8(
        why, code(3), _mm256_or_si256(_mm256_cmpeq_epi32(k, first), _mm256_cmpeq_epi32(k, last)));
    const __m256 tex = _mm256_loadu_ps(r.texture + x);
    why = _mm256_blendv_epi8(
        why, code(2), _mm256_castps_si256(_mm256_cmp_ps(tex, texture_threshold, _CMP_LT_OQ)));
    const __m128i w16 =
        _mm_packs_epi32(_mm256_castsi256_si128(why), _mm256_extracti128_si256(why, 1));
    _mm_storel_epi64(reinterpret_cast<__m128i*>(r.reason + x), _mm_packus_epi16(w16, w16));

    const __m256 denom =
        _mm256_add_ps(_mm256_mul_ps(equi, _mm256_sub_ps(_mm256_max_ps(cp, cn), c0)),
                      _mm256_mul_ps(para, _mm256_sub_ps(sum, _mm256_mul_ps(two, c0))));
    const __m256 ratio =
        _mm256_div_ps(_mm256_sub_ps(cp, cn), _mm256_mul_ps(two, _mm256_max_ps(denom, tiny)));
    const __m256 clamped = _mm256_min_ps(_mm256_max_ps(ratio, minus_half), half);
    const __m256 delta = _mm256_and_ps(clamped, _mm256_cmp_ps(denom, zero, _CMP_GT_OQ));
    const __m256 d =
        _mm256_add_ps(_mm256_add_ps(d_min, _mm256_cvtepi32_ps(k)), _mm256_mul_ps(subpixel, delta));
    _mm256_storeu_ps(r.disparity + x, d);
  }
  if (x < x_end) classify_pixels_generic(r, x, x_end);
}

}  // namespace gridwalk::stereo::detail
