#include "gridwalk/map/dense_map.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>

#include "gridwalk/core/atomic_file.hpp"
#include "gridwalk/core/error.hpp"
#include "gridwalk/core/parallel_rows.hpp"
#include "map_file.hpp"
#include "map_kernel.hpp"
#include "map_traversal.hpp"

namespace gridwalk::map {
namespace {

// The map's key space on the lattice: cell (i, j, k) of the grid is key n0 + (i, j, k), centred
// at lattice0 + resolution * key. A grid on OctoMap's lattice (as from_bounds makes) uses the
// lattice's own keys, so that it labels cells exactly as a SparseGridMap does.
struct KeySpace {
  Eigen::Vector3i n0 = Eigen::Vector3i::Zero();
  Eigen::Vector3d lattice0 = Eigen::Vector3d::Zero();
};

KeySpace key_space(const GridSpec& g) {
  KeySpace s;
  bool aligned = true;
  for (int a = 0; a < 3; ++a) {
    const double n = std::round(g.origin[a] / g.resolution - 0.5);
    aligned = aligned && std::abs((n + 0.5) * g.resolution - g.origin[a]) <= 1e-9 * g.resolution &&
              std::abs(n) < 1e9;
    s.n0[a] = aligned ? static_cast<int>(n) : 0;
  }
  if (aligned) {
    s.lattice0 = Eigen::Vector3d::Constant(0.5 * g.resolution);
  } else {
    s.n0.setZero();
    s.lattice0 = g.origin;
  }
  return s;
}

// For every row (j, k), k in [k_begin, k_end), of cells whose centres may project into the image
// with a camera depth in [z_min, z_max]: visit(first_index, codes, count) with one code per
// cell of the run.
template <typename Visit>
void traverse(const GridSpec& g, const DepthFrame& f, double z_min, double z_max, double tolerance,
              int k_begin, int k_end, bool simd, Visit&& visit) {
  const KeySpace ks = key_space(g);
  const detail::FrameTraversal t(f, ks.lattice0, g.resolution, z_min, z_max, tolerance, simd);
  std::vector<std::uint8_t> codes(static_cast<std::size_t>(g.size.x()) + 2);
  for (int k = k_begin; k < k_end; ++k) {
    for (int j = 0; j < g.size.y(); ++j) {
      int lo = 0, hi = 0;
      if (!t.row(ks.n0.x(), ks.n0.x() + g.size.x() - 1, ks.n0.y() + j, ks.n0.z() + k, codes.data(),
                 &lo, &hi))
        continue;
      visit(g.index(CellKey{lo - ks.n0.x(), j, k}), codes.data(), hi - lo + 1);
    }
  }
}

constexpr const char (&kMagic)[8] = detail::kMapFileMagic;
constexpr std::uint32_t kVersion = detail::kDenseMapFileVersion;
using detail::get;
using detail::put;

}  // namespace

DenseGridMap::DenseGridMap(const GridSpec& spec, const MapOptions& options)
    : GridMap(spec.resolution, options), spec_(spec) {
  spec_.validate(kMaxCells);
  options_.validate();
  cells_.assign(static_cast<std::size_t>(spec_.cell_count()), 0u);
}

void DenseGridMap::integrate(const DepthFrame& frame) {
  detail::check_depth_frame(frame);
  const float tol =
      static_cast<float>(options_.tolerance_m > 0 ? options_.tolerance_m : spec_.resolution);
  std::uint32_t* cells = cells_.data();
  const bool avx2 = options_.simd && detail::cpu_has_avx2_fma();
  const int nz = spec_.size.z();
  const int threads = std::max(1, std::min(options_.threads, nz));
  std::atomic<std::int64_t> updated{0};
  parallel_rows(nz, threads, [&](int k0, int k1) {
    std::int64_t n_updated = 0;
    traverse(spec_, frame, options_.band_near_m, options_.band_far_m, tol, k0, k1, options_.simd,
             [&](std::int64_t first, const std::uint8_t* codes, int n) {
               n_updated += detail::count_labelled(codes, n);
               if (avx2) {
                 detail::accumulate_row_avx2(codes, cells + first, n);
               } else {
                 detail::accumulate_row_generic(codes, cells + first, n);
               }
             });
    updated += n_updated;
  });
  last_updated_ = updated;
  ++frames_;
}

DenseGridMap DenseGridMap::window(const GridMap& map, const GridSpec& box) {
  DenseGridMap out(box, map.options());
  out.frames_ = map.frames();
  const GridSpec src = map.bounds();
  const double res = map.resolution();
  Eigen::Vector3i shift;  // a key of the map's bounds less the window's key of the same cell
  for (int a = 0; a < 3; ++a) {
    const double d = (src.origin[a] - box.origin[a]) / res;
    shift[a] = static_cast<int>(std::lround(d));
    if (std::abs(box.resolution - res) > 1e-12 * res || std::abs(d - shift[a]) > 1e-6)
      throw InputError("map window " + box.describe() + " at [" + format_number(box.origin.x()) +
                       ", " + format_number(box.origin.y()) + ", " +
                       format_number(box.origin.z()) + "]: not on the map's lattice (" +
                       format_number(res) + " m cells)");
  }
  const Eigen::Vector3i n = box.size;
  map.for_each_block([&](const CellBlockView& b) {
    // The block's cells in the window's keys, clipped to it.
    Eigen::Vector3i lo, hi;
    const int first[3] = {b.first.i, b.first.j, b.first.k};
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::max(0, first[a] + shift[a]);
      hi[a] = std::min(n[a], first[a] + shift[a] + b.size[a]);
      if (lo[a] >= hi[a]) return;
    }
    for (int k = lo.z(); k < hi.z(); ++k) {
      for (int j = lo.y(); j < hi.y(); ++j) {
        const CellKey from{lo.x() - shift.x(), j - shift.y(), k - shift.z()};
        const std::uint32_t* row = &b.cells[(from.i - b.first.i) +
                                            static_cast<std::int64_t>(b.size.x()) *
                                                ((from.j - b.first.j) +
                                                 static_cast<std::int64_t>(b.size.y()) *
                                                     (from.k - b.first.k))];
        std::copy(row, row + (hi.x() - lo.x()),
                  out.cells_.begin() + out.spec_.index(CellKey{lo.x(), j, k}));
      }
    }
  });
  return out;
}

bool DenseGridMap::find_block(const CellKey& k, CellBlockView* out) const {
  if (k.i < 0 || k.j < 0 || k.k < 0 || k.i >= spec_.size.x() || k.j >= spec_.size.y() ||
      k.k >= spec_.size.z())
    return false;
  out->first = CellKey{0, 0, 0};
  out->size = spec_.size;
  out->cells = cells_.data();
  return true;
}

void DenseGridMap::for_each_block(const std::function<void(const CellBlockView&)>& visit) const {
  CellBlockView v;
  v.size = spec_.size;
  v.cells = cells_.data();
  visit(v);
}

void DenseGridMap::label_frame(const GridSpec& spec, const DepthFrame& frame, double tolerance_m,
                               std::vector<FrameLabel>* labels) {
  detail::check_depth_frame(frame);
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

void DenseGridMap::save(const std::string& path) const {
  std::string out;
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
  put(&out, detail::crc32_of(cells_.data(), cells_.size() * sizeof(std::uint32_t)));
  // The cells are written straight from memory (no copy of the map).
  write_file_atomically(path, [&](const std::string& tmp) {
    std::ofstream f(tmp, std::ios::binary);
    f.write(out.data(), static_cast<std::streamsize>(out.size()));
    f.write(reinterpret_cast<const char*>(cells_.data()),
            static_cast<std::streamsize>(cells_.size() * sizeof(std::uint32_t)));
    f.close();
    return !f.fail();
  });
}

DenseGridMap DenseGridMap::load(const std::string& path) { return parse(read_file(path), path); }

DenseGridMap DenseGridMap::parse(const std::string& in, const std::string& path) {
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
  if (ok && version == detail::kSparseMapFileVersion) {
    throw InputError("map file " + path +
                     " holds a sparse map (version 2); this reader takes the dense layout only");
  }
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
  m.resolution_ = m.spec_.resolution;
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
  if (detail::crc32_of(m.cells_.data(), count * sizeof(std::uint32_t)) != crc)
    throw InputError("map file " + path + " is corrupt (CRC mismatch)");
  m.frames_ = frames;
  return m;
}

}  // namespace gridwalk::map
