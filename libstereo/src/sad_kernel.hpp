#pragma once
// The SAD cost kernel: box sums of |I_L(x) - I_R(x - d)| over the window, kept incrementally
// (column sums updated by one row in, one row out; row sums by one column in, one column out),
// and for every pixel the index of the minimum cost with the costs at the minimum and its two
// neighbours. Everything else (filters, sub-pixel fit) happens on these outputs.

#include <cstddef>
#include <cstdint>
#include <new>
#include <vector>

namespace gridwalk::stereo::detail {

/// Where the kernel computes and how.
struct KernelGeometry {
  int width = 0;            //!< image width [px]
  int half = 0;             //!< w: the window is (2w+1) x (2w+1)
  int min_disparity = 0;    //!< d of k = 0
  int num_disparities = 0;  //!< N
  int padded = 0;           //!< N rounded up to a multiple of 16
  int x_begin = 0;          //!< first output column: w + max(d_min, 0)
  int x_full = 0;  //!< first column whose window fits for every disparity: w + max(d_max, 0).
                   //!< Columns in [x_begin, x_full) search only d <= x - w.
  int x_end = 0;   //!< one past the last output column
  int shift = 0;   //!< > 0: cost = min over windows shifted by -shift, 0, +shift columns
};

/// The two images as the kernel reads them.
struct KernelImages {
  const std::uint8_t* left = nullptr;  //!< left image rows
  std::size_t left_stride = 0;
  /// Right image rows reversed: right_reversed[r][j] = R[r][width - 1 - j], zero-padded to
  /// width + padded + 32 columns, so that R[r][x - d] for d = d_min + k, k = 0.. is contiguous
  /// at right_reversed[r][width - 1 - x + d_min + k].
  const std::uint8_t* right_reversed = nullptr;
  std::size_t right_stride = 0;
};

/// Per-pixel results, row-major with stride `width`.
struct KernelOutput {
  std::int16_t* best = nullptr;   //!< k of the minimum cost (first one on ties)
  std::uint32_t* cost = nullptr;  //!< cost at k
  /// Costs at k - 1 and k + 1, mirrored at the ends of the searched range (at k + 1 when k = 0,
  /// at k - 1 when k is the last searched; at k when only one disparity is searched).
  std::uint32_t* cost_prev = nullptr;
  std::uint32_t* cost_next = nullptr;
  /// Optional (nullptr = not computed): for every right pixel xr, the k whose left pixel
  /// xr + d_min + k has the smallest cost at that k (the right view's own winner), indexed by xr.
  std::int16_t* right_best = nullptr;
  /// Optional: the smallest cost at least two disparities away from the minimum.
  std::uint32_t* cost_second = nullptr;
};

/// Allocates on 64-byte boundaries, so that rows of whole vectors are aligned.
template <typename T>
struct AlignedAllocator {
  using value_type = T;
  AlignedAllocator() = default;
  template <typename U>
  AlignedAllocator(const AlignedAllocator<U>&) {}  // NOLINT(google-explicit-constructor)
  T* allocate(std::size_t n) {
    return static_cast<T*>(::operator new (n * sizeof(T), std::align_val_t{64}));
  }
  void deallocate(T* p, std::size_t) { ::operator delete (p, std::align_val_t{64}); }
  bool operator==(const AlignedAllocator&) const { return true; }
  bool operator!=(const AlignedAllocator&) const { return false; }
};
template <typename T>
using AlignedVector = std::vector<T, AlignedAllocator<T>>;

/// Column sums and running row sums of one band of rows; kept between frames.
struct KernelScratch {
  AlignedVector<std::uint16_t> column16;
  AlignedVector<std::uint16_t> row16;
  AlignedVector<std::uint32_t> column32;
  std::vector<std::uint32_t> right_cost32;
  std::vector<std::uint16_t> right_cost16;
  std::vector<std::uint16_t> right_idx16;
};

/// Computes output rows [y_begin, y_end) with 16-bit costs and AVX2. Requires
/// (2w+1)^2 * (largest pixel difference) < 65536.
void sad_rows_avx2(const KernelImages& images, const KernelGeometry& g, int y_begin, int y_end,
                   const KernelOutput& out, KernelScratch* scratch);

/// Portable version (compiler-vectorised), 16- or 32-bit costs.
void sad_rows_generic(const KernelImages& images, const KernelGeometry& g, int y_begin, int y_end,
                      bool wide_costs, const KernelOutput& out, KernelScratch* scratch);

/// Per-pixel filters and sub-pixel fit of one row of kernel outputs (see MatcherOptions for the
/// meaning of each threshold). Costs must be below 2^31.
struct ClassifyRow {
  const std::int16_t* best = nullptr;
  const std::uint32_t* cost = nullptr;
  const std::uint32_t* cost_prev = nullptr;
  const std::uint32_t* cost_next = nullptr;
  const std::uint32_t* cost_second = nullptr;  //!< compared when uniqueness > 0 (UINT32_MAX = none)
  const float* texture = nullptr;              //!< 2 x the window mean of |dI/dx|
  float texture_threshold = 0;                 //!< on the texture row's scale; -inf = off
  float sharp_keep = 1e30f;  //!< (1 - Sharp_thd) / 2; removed when c0 > keep * (c- + c+)
  bool sharp_zero = false;   //!< remove when c- + c+ = 0
  std::uint32_t min_sad_limit = 0x7FFFFFFF;  //!< removed when c0 is above
  float uniqueness = 0;                      //!< removed when second < c0 * this
  bool limit = false;                        //!< limit filter: remove k = 0 and k = last(x)
  int n = 0;                                 //!< N
  int last_offset = 0;  //!< last(x) = min(N - 1, x - last_offset) (= w + d_min)
  bool equiangular = true;
  bool subpixel = true;
  float d_min = 0;
  std::uint8_t* reason = nullptr;  //!< out: Rejection code (0 = valid so far)
  float* disparity = nullptr;      //!< out: d_min + k (+ sub-pixel offset), written for every pixel
};
void classify_pixels_avx2(const ClassifyRow& row, int x_begin, int x_end);
void classify_pixels_generic(const ClassifyRow& row, int x_begin, int x_end);

/// True when this CPU runs the AVX2 kernel.
bool cpu_has_avx2();

}  // namespace gridwalk::stereo::detail
