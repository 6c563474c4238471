#pragma once
// The per-row kernel of the projective map update: for cells i0..i1 of one grid row, the camera
// coordinates are base + i * step; each cell gets a code saying what the depth image says of it.

#include <cstddef>
#include <cstdint>

namespace gridwalk::map::detail {

// What the depth image says of a cell.
constexpr std::uint8_t kSkip = 0;      // outside the image or the depth band
constexpr std::uint8_t kNoRange = 1;   // in view, no range at the pixel
constexpr std::uint8_t kOccupied = 2;  // |Z - z| < tolerance
constexpr std::uint8_t kVacant = 3;    // z < Z
constexpr std::uint8_t kHidden = 4;    // z > Z

struct RowProjection {
  float bx, by, bz;      // camera coordinates of cell 0 of the row [m]
  float sx, sy, sz;      // change per cell along the row [m]
  float fx, fy, cx, cy;  // cx, cy already + 0.5 (rounding to the nearest pixel by truncation)
  int width, height;
  float z_min, z_max, tolerance;
  const float* depth;
  std::size_t stride;  // floats per depth row
};

void project_row_avx2(const RowProjection& p, int i0, int i1, std::uint8_t* codes);
void project_row_generic(const RowProjection& p, int i0, int i1, std::uint8_t* codes);

/// The paper's accumulation (III-D) of n cells from their codes. Cell layout: bits 0-1 state
/// (0 OutOfView, 1 Observed, 2 Hidden, 3 Unknown), 2-16 CNT_o, 17-31 CNT_v; a counter at 32767
/// halves both before counting.
void accumulate_row_avx2(const std::uint8_t* codes, std::uint32_t* cells, int n);
void accumulate_row_generic(const std::uint8_t* codes, std::uint32_t* cells, int n);
bool cpu_has_avx2_fma();

/// The cells of a run that a view labels (code other than kSkip).
inline std::int64_t count_labelled(const std::uint8_t* codes, int n) {
  std::int64_t c = 0;
  for (int i = 0; i < n; ++i) c += codes[i] != kSkip;
  return c;
}

}  // namespace gridwalk::map::detail
