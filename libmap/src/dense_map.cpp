#include "gridwalk/map/dense_map.hpp"

#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <thread>

#include "gridwalk/core/atomic_file.hpp"
#include "gridwalk/core/error.hpp"
#include "map_kernel.hpp"

namespace gridwalk::map {
namespace {

// Cell layout: bits 0-1 state, 2-16 CNT_o, 17-31 CNT_v.
constexpr std::uint32_t kStateMask = 3u;
constexpr std::uint32_t kMax = DenseGridMap::kCounterMax;

inline std::uint32_t pack(std::uint32_t state, std::uint32_t o, std::uint32_t v) {
  return state | (o << 2) | (v << 17);
}

// The integer range of i for which a + b i >= 0 (lo, hi narrowed in place).
inline void clip(double a, double b, double* lo, double* hi) {
  if (b > 0) {
    *lo = std::max(*lo, -a / b);
  } else if (b < 0) {
    *hi = std::min(*hi, -a / b);
  } else if (a < 0) {
    *lo = 1, *hi = 0;  // never
  }
}

// For every row (j, k), k in [k_begin, k_end), of cells whose centres may project into the image
// with a camera depth in [z_min, z_max]: visit(first_index, codes, count) with one RowCode per
// cell of the run.
template <typename Visit>
void traverse(const GridSpec& g, const DepthFrame& f, double z_min, double z_max, double tolerance,
              int k_begin, int k_end, bool simd, Visit&& visit) {
  const Eigen::Isometry3d X_CW = f.X_WC.inverse();
  const Eigen::Vector3d step = X_CW.linear().col(0) * g.resolution;
  const PinholeCamera& c = f.camera;
  const double fx = c.fx, fy = c.fy, cx = c.cx, cy = c.cy;
  const int W = c.width, H = c.height;
  detail::RowProjection p;
  p.sx = static_cast<float>(step.x()), p.sy = static_cast<float>(step.y()),
  p.sz = static_cast<float>(step.z());
  p.fx = static_cast<float>(fx), p.fy = static_cast<float>(fy);
  p.cx = static_cast<float>(cx + 0.5), p.cy = static_cast<float>(cy + 0.5);
  p.width = W, p.height = H;
  p.z_min = static_cast<float>(z_min), p.z_max = static_cast<float>(std::min(z_max, 1e30));
  p.tolerance = static_cast<float>(tolerance);
  p.depth = f.depth_m.ptr<float>();
  p.stride = f.depth_m.step1();
  const bool avx2 = simd && detail::cpu_has_avx2_fma();
  std::vector<std::uint8_t> codes(static_cast<std::size_t>(g.size.x()));
  for (int k = k_begin; k < k_end; ++k) {
    for (int j = 0; j < g.size.y(); ++j) {
      const Eigen::Vector3d base = X_CW * (g.origin + g.resolution * Eigen::Vector3d(0, j, k));
      // The cells of this row in the frustum and the band: six linear conditions on i.
      double lo = 0, hi = g.size.x() - 1;
      clip(base.z() - z_min, step.z(), &lo, &hi);
      if (std::isfinite(z_max)) clip(z_max - base.z(), -step.z(), &lo, &hi);
      clip(fx * base.x() + (cx + 0.5) * base.z(), fx * step.x() + (cx + 0.5) * step.z(), &lo, &hi);
      clip(-(fx * base.x() + (cx - W + 0.5) * base.z()),
           -(fx * step.x() + (cx - W + 0.5) * step.z()), &lo, &hi);
      clip(fy * base.y() + (cy + 0.5) * base.z(), fy * step.y() + (cy + 0.5) * step.z(), &lo, &hi);
      clip(-(fy * base.y() + (cy - H + 0.5) * base.z()),
           -(fy * step.y() + (cy - H + 0.5) * step.z()), &lo, &hi);
      if (!(lo <= hi)) continue;
      // One cell of margin each way: the exact tests of the kernel decide.
      const int i0 = std::max(0, static_cast<int>(std::floor(lo)) - 1);
      const int i1 = std::min(g.size.x() - 1, static_cast<int>(std::ceil(hi)) + 1);
      p.bx = static_cast<float>(base.x()), p.by = static_cast<float>(base.y()),
      p.bz = static_cast<float>(base.z());
      if (avx2) {
        detail::project_row_avx2(p, i0, i1, codes.data());
      } else {
        detail::project_row_generic(p, i0, i1, codes.data());
      }
      visit(g.index(CellKey{i0, j, k}), codes.data(), i1 - i0 + 1);
    }
  }
}

template <typename Body>
void parallel_over_k(int nz, int threads, Body&& body) {
  threads = std::max(1, std::min(threads, nz));
  if (threads == 1) {
    body(0, nz);
    return;
  }
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t)
    pool.emplace_back(body, nz * t / threads, nz * (t + 1) / threads);
  body(0, nz / threads);
  for (std::thread& t : pool) t.join();
}

void check_frame(const DepthFrame& f) {
  FieldErrors e;
  if (f.depth_m.empty()) e.add("depth", "empty", "an image");
  if (f.camera.width != f.depth_m.cols || f.camera.height != f.depth_m.rows) {
    e.add("camera size", std::to_string(f.camera.width) + "x" + std::to_string(f.camera.height),
          "the depth image's " + std::to_string(f.depth_m.cols) + "x" +
              std::to_string(f.depth_m.rows));
  }
  if (!(f.camera.fx > 0) || !(f.camera.fy > 0))
    e.add("focal length", format_number(f.camera.fx), "> 0");
  if (!f.X_WC.matrix().allFinite()) e.add("pose", "non-finite", "finite");
  e.throw_if_any("bad depth frame");
}

// Header of the native file (little-endian, as written by this machine).
constexpr char kMagic[8] = {'G', 'W', 'D', 'G', 'M', 'A', 'P', '\n'};
constexpr std::uint32_t kVersion = 1;

template <typename T>
void put(std::string* out, const T& v) {
  out->append(reinterpret_cast<const char*>(&v), sizeof(T));
}
template <typename T>
bool get(const std::string& in, std::size_t* at, T* v) {
  if (*at + sizeof(T) > in.size()) return false;
  std::memcpy(v, in.data() + *at, sizeof(T));
  *at += sizeof(T);
  return true;
}

}  // namespace

const char* frame_label_name(FrameLabel l) {
  switch (l) {
    case FrameLabel::kOutOfView:
      return "OutOfView";
    case FrameLabel::kOccupied:
      return "Occupied";
    case FrameLabel::kVacant:
      return "Vacant";
    case FrameLabel::kHidden:
      return "Hidden";
    case FrameLabel::kUnknown:
      return "Unknown";
  }
  return "?";
}

const char* cell_state_name(CellState s) {
  switch (s) {
    case CellState::kOutOfView:
      return "OutOfView";
    case CellState::kObserved:
      return "Observed";
    case CellState::kHidden:
      return "Hidden";
    case CellState::kUnknown:
      return "Unknown";
  }
  return "?";
}

void MapOptions::validate() const {
  FieldErrors e;
  if (!(band_near_m > 0) || !std::isfinite(band_near_m))
    e.add("band near", format_number(band_near_m), "> 0");
  if (!(band_far_m > band_near_m) || !std::isfinite(band_far_m))
    e.add("band far", format_number(band_far_m), "> band near, finite");
  if (!(p_thd_pct >= 0 && p_thd_pct <= 100))
    e.add("p-thd", format_number(p_thd_pct), "0 to 100 (%)");
  if (!(tolerance_m < 0 || (tolerance_m > 0 && std::isfinite(tolerance_m)))) {
    e.add("tolerance", format_number(tolerance_m), "> 0 (or < 0 for the resolution)");
  }
  if (threads < 1 || threads > 256) e.add("threads", std::to_string(threads), "1 to 256");
  e.throw_if_any("bad map options");
}

DenseGridMap::DenseGridMap(const GridSpec& spec, const MapOptions& options)
    : spec_(spec), options_(options) {
  spec_.validate(kMaxCells);
  options_.validate();
  cells_.assign(static_cast<std::size_t>(spec_.cell_count()), pack(0, 0, 0));
}

void DenseGridMap::set_p_thd(double p_thd_pct) {
  MapOptions o = options_;
  o.p_thd_pct = p_thd_pct;
  o.validate();
  options_ = o;
}

void DenseGridMap::integrate(const DepthFrame& frame) {
  check_frame(frame);
  const float tol =
      static_cast<float>(options_.tolerance_m > 0 ? options_.tolerance_m : spec_.resolution);
  std::uint32_t* cells = cells_.data();
  const bool avx2 = options_.simd && detail::cpu_has_avx2_fma();
  parallel_over_k(spec_.size.z(), options_.threads, [&](int k0, int k1) {
    traverse(spec_, frame, options_.band_near_m, options_.band_far_m, tol, k0, k1, options_.simd,
             [&](std::int64_t first, const std::uint8_t* codes, int n) {
               if (avx2) {
                 detail::accumulate_row_avx2(codes, cells + first, n);
               } else {
                 detail::accumulate_row_generic(codes, cells + first, n);
               }
             });
  });
  ++frames_;
}

void DenseGridMap::label_frame(const GridSpec& spec, const DepthFrame& frame, double tolerance_m,
                               std::vector<FrameLabel>* labels) {
  check_frame(frame);
  labels->assign(static_cast<std::size_t>(spec.cell_count()), FrameLabel::kOutOfView);
  const float tol = static_cast<float>(tolerance_m > 0 ? tolerance_m : spec.resolution);
  FrameLabel* out = labels->data();
  static constexpr FrameLabel kLabel[5] = {FrameLabel::kOutOfView, FrameLabel::kUnknown,
                                           FrameLabel::kOccupied, FrameLabel::kVacant,
                                           FrameLabel::kHidden};
  traverse(spec, frame, 1e-6, std::numeric_limits<double>::infinity(), tol, 0, spec.size.z(), true,
           [&](std::int64_t first, const std::uint8_t* codes, int n) {
             for (int i = 0; i < n; ++i) out[first + i] = kLabel[codes[i]];
           });
}

double DenseGridMap::probability_pct(std::int64_t index) const {
  if (state(index) != CellState::kObserved) return std::numeric_limits<double>::quiet_NaN();
  const double o = cnt_o(index), v = cnt_v(index);
  return o + v > 0 ? 100.0 * o / (o + v) : std::numeric_limits<double>::quiet_NaN();
}

Occupancy DenseGridMap::occupancy(std::int64_t index) const {
  if (state(index) != CellState::kObserved) return Occupancy::kUnknown;
  const double o = cnt_o(index), v = cnt_v(index);
  return 100.0 * o >= options_.p_thd_pct * (o + v) ? Occupancy::kOccupied : Occupancy::kFree;
}

MapStats DenseGridMap::stats() const {
  MapStats s;
  s.cells = static_cast<std::int64_t>(cells_.size());
  for (std::int64_t i = 0; i < s.cells; ++i) {
    switch (state(i)) {
      case CellState::kOutOfView:
        ++s.out_of_view;
        break;
      case CellState::kObserved:
        ++s.observed;
        break;
      case CellState::kHidden:
        ++s.hidden;
        break;
      case CellState::kUnknown:
        ++s.unknown;
        break;
    }
    const Occupancy o = occupancy(i);
    s.occupied += o == Occupancy::kOccupied;
    s.free += o == Occupancy::kFree;
  }
  return s;
}

void DenseGridMap::save(const std::string& path) const {
  std::string out;
  out.reserve(128 + cells_.size() * 4);
  out.append(kMagic, sizeof(kMagic));
  put(&out, kVersion);
  for (int a = 0; a < 3; ++a) put(&out, spec_.origin[a]);
  for (int a = 0; a < 3; ++a) put(&out, static_cast<std::int32_t>(spec_.size[a]));
  put(&out, spec_.resolution);
  put(&out, options_.band_near_m);
  put(&out, options_.band_far_m);
  put(&out, options_.p_thd_pct);
  put(&out, options_.tolerance_m);
  put(&out, static_cast<std::int64_t>(frames_));
  put(&out, static_cast<std::uint64_t>(cells_.size()));
  const uLong crc = crc32(crc32(0L, Z_NULL, 0), reinterpret_cast<const Bytef*>(cells_.data()),
                          static_cast<uInt>(cells_.size() * sizeof(std::uint32_t)));
  put(&out, static_cast<std::uint32_t>(crc));
  out.append(reinterpret_cast<const char*>(cells_.data()), cells_.size() * sizeof(std::uint32_t));
  write_bytes_atomically(path, out);
}

DenseGridMap DenseGridMap::load(const std::string& path) {
  const std::string in = read_file(path);
  if (in.size() < sizeof(kMagic) || std::memcmp(in.data(), kMagic, sizeof(kMagic)) != 0) {
    throw InputError("not a gridwalk map file: " + path);
  }
  std::size_t at = sizeof(kMagic);
  std::uint32_t version = 0;
  DenseGridMap m;
  std::int32_t size[3];
  std::int64_t frames = 0;
  std::uint64_t count = 0;
  std::uint32_t crc = 0;
  bool ok = get(in, &at, &version);
  if (ok && version != kVersion) {
    throw InputError("map file " + path + " has version " + std::to_string(version) +
                     "; this gridwalk reads version " + std::to_string(kVersion));
  }
  for (int a = 0; a < 3; ++a) ok = ok && get(in, &at, &m.spec_.origin[a]);
  for (int a = 0; a < 3; ++a) ok = ok && get(in, &at, &size[a]);
  ok = ok && get(in, &at, &m.spec_.resolution) && get(in, &at, &m.options_.band_near_m) &&
       get(in, &at, &m.options_.band_far_m) && get(in, &at, &m.options_.p_thd_pct) &&
       get(in, &at, &m.options_.tolerance_m) && get(in, &at, &frames) && get(in, &at, &count) &&
       get(in, &at, &crc);
  if (!ok) throw InputError("truncated map file header: " + path);
  m.spec_.size = Eigen::Vector3i(size[0], size[1], size[2]);
  try {
    m.spec_.validate(kMaxCells);
    m.options_.validate();
  } catch (const InputError& e) {
    throw InputError("map file " + path + ": " + e.what());
  }
  if (count != static_cast<std::uint64_t>(m.spec_.cell_count()) || frames < 0) {
    throw InputError("map file " + path + " is inconsistent: " + std::to_string(count) +
                     " cells for " + m.spec_.describe());
  }
  if (in.size() - at != count * sizeof(std::uint32_t)) {
    throw InputError("truncated map file: " + path + " (" + std::to_string(in.size() - at) +
                     " of " + std::to_string(count * sizeof(std::uint32_t)) + " cell bytes)");
  }
  m.cells_.resize(count);
  std::memcpy(m.cells_.data(), in.data() + at, count * sizeof(std::uint32_t));
  const uLong actual = crc32(crc32(0L, Z_NULL, 0), reinterpret_cast<const Bytef*>(m.cells_.data()),
                             static_cast<uInt>(count * sizeof(std::uint32_t)));
  if (static_cast<std::uint32_t>(actual) != crc)
    throw InputError("map file " + path + " is corrupt (CRC mismatch)");
  m.frames_ = frames;
  return m;
}

}  // namespace gridwalk::map
