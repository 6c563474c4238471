// Included by map_kernel_generic.cpp and map_kernel_avx2.cpp (compiled for AVX2): the same loop,
// vectorised by the compiler for each instruction set. PROJECT_ROW names the function.
#include <algorithm>
#include <cmath>

namespace gridwalk::map::detail {

void PROJECT_ROW(const RowProjection& p, int i0, int i1, std::uint8_t* __restrict codes) {
  const float* __restrict depth = p.depth;
  const float W = static_cast<float>(p.width), H = static_cast<float>(p.height);
  const int stride = static_cast<int>(p.stride);  // 32-bit offsets let the compiler gather
  for (int i = i0; i <= i1; ++i) {
    const float fi = static_cast<float>(i);
    const float z = p.bz + p.sz * fi;
    const float inv = 1.0f / z;
    const float u = p.fx * (p.bx + p.sx * fi) * inv + p.cx;
    const float v = p.fy * (p.by + p.sy * fi) * inv + p.cy;
    const bool in = (z >= p.z_min) & (z <= p.z_max) & (u >= 0.0f) & (v >= 0.0f) & (u < W) & (v < H);
    // Out-of-view cells read a clamped pixel: a harmless, in-bounds load that vectorises.
    // Clamped as floats first, so that the conversion is always defined (NaN goes to 0).
    float uc = u > 0.0f ? u : 0.0f, vc = v > 0.0f ? v : 0.0f;
    uc = uc < W - 1 ? uc : W - 1;
    vc = vc < H - 1 ? vc : H - 1;
    const int iu = static_cast<int>(uc), iv = static_cast<int>(vc);
    const float Z = depth[iv * stride + iu];
    const bool finite = Z < 1e30f;  // depths are positive or +inf (NaN compares false too)
    std::uint8_t c = z < Z ? kVacant : kHidden;
    c = std::fabs(Z - z) < p.tolerance ? kOccupied : c;
    // Negative: no surface known, but nothing before -Z (free up to there, no range beyond).
    const std::uint8_t c_free = z < -Z - p.tolerance ? kVacant : kNoRange;
    c = Z < 0.0f ? c_free : c;
    c = finite ? c : kNoRange;
    codes[i - i0] = in ? c : kSkip;
  }
}

void ACCUMULATE_ROW(const std::uint8_t* __restrict codes, std::uint32_t* __restrict cells, int n) {
  constexpr std::uint32_t kMax = 32767, kObs = 1, kHid = 2, kUnk = 3, kOov = 0;
  for (int i = 0; i < n; ++i) {
    const std::uint32_t c = codes[i], cell = cells[i];
    const std::uint32_t state = cell & 3u;
    std::uint32_t o = (cell >> 2) & kMax, v = cell >> 17;
    const std::uint32_t occ = c == kOccupied, vac = c == kVacant;
    const bool saturated = (occ & (o == kMax)) | (vac & (v == kMax));
    o = saturated ? (o + 1) >> 1 : o;
    v = saturated ? (v + 1) >> 1 : v;
    o += occ;
    v += vac;
    std::uint32_t s = (occ | vac) ? kObs : state;
    s = ((c == kNoRange) & (state != kObs)) ? kUnk : s;  // no range: Unknown unless Observed
    s = ((c == kHidden) & (state == kOov)) ? kHid : s;   // behind: Hidden unless seen otherwise
    cells[i] = s | (o << 2) | (v << 17);
  }
}

}  // namespace gridwalk::map::detail
