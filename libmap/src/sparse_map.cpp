#include "gridwalk/map/sparse_map.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <fstream>
#include <optional>

#include "gridwalk/core/atomic_file.hpp"
#include "gridwalk/core/error.hpp"
#include "gridwalk/core/parallel_rows.hpp"
#include "map_file.hpp"
#include "map_kernel.hpp"
#include "map_traversal.hpp"

namespace gridwalk::map {
namespace {

// Blocks whose codes are computed before the map is touched, per pass (bounds the scratch).
constexpr int kBlocksPerPass = 1024;

int floor_div(int a, int b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }

LatticeKey lattice_key(const Eigen::Vector3d& p, double resolution) {
  LatticeKey k;
  for (int a = 0; a < 3; ++a) {
    const double f = std::floor(p[a] / resolution);
    k[a] = static_cast<int>(std::clamp(f, -1e9, 1e9));
  }
  return k;
}

}  // namespace

void SparseMapOptions::validate() const {
  FieldErrors e;
  if (block_edge != 4 && block_edge != 8 && block_edge != 16 && block_edge != 32)
    e.add("block edge", std::to_string(block_edge), "4, 8, 16 or 32 cells");
  static const char* kAxis[3] = {"x", "y", "z"};
  for (int a = 0; a < 3; ++a) {
    if (!(clip_min[a] < clip_max[a]) || std::isnan(clip_min[a]) || std::isnan(clip_max[a])) {
      e.add(std::string("clip ") + kAxis[a],
            format_number(clip_min[a]) + ":" + format_number(clip_max[a]), "min < max");
    }
  }
  if (max_blocks < 1) e.add("max blocks", std::to_string(max_blocks), ">= 1");
  e.throw_if_any("bad sparse map options");
}

SparseGridMap::SparseGridMap(double resolution, const MapOptions& options,
                             const SparseMapOptions& sparse)
    : GridMap(resolution, options), sparse_(sparse) {
  if (!(resolution > 0) || !std::isfinite(resolution) || resolution < 1e-4)
    throw InputError("bad sparse map: resolution = " + format_number(resolution) +
                     " (expected a number of metres >= 0.0001)");
  options_.validate();
  sparse_.validate();
  // Cells whose centres lie in the clip box (and within +-1e9 keys).
  for (int a = 0; a < 3; ++a) {
    clip_lo_[a] =
        static_cast<int>(std::clamp(std::ceil(sparse_.clip_min[a] / resolution - 0.5), -1e9, 1e9));
    clip_hi_[a] =
        static_cast<int>(std::clamp(std::floor(sparse_.clip_max[a] / resolution - 0.5), -1e9, 1e9));
  }
}

std::uint64_t SparseGridMap::pack(const LatticeKey& b) {
  // 21 bits a key: +-2^20 blocks, past 100 km even at 1 cm cells in blocks of 4.
  auto field = [](int v) { return static_cast<std::uint64_t>(v + (1 << 20)) & 0x1FFFFFu; };
  return field(b.x()) | (field(b.y()) << 21) | (field(b.z()) << 42);
}

std::int64_t SparseGridMap::find(const LatticeKey& block) const {
  const auto it = index_.find(pack(block));
  return it == index_.end() ? -1 : static_cast<std::int64_t>(it->second);
}

void SparseGridMap::add_block(const LatticeKey& block) {
  const std::size_t n =
      static_cast<std::size_t>(sparse_.block_edge) * sparse_.block_edge * sparse_.block_edge;
  index_.emplace(pack(block), static_cast<std::uint32_t>(keys_.size()));
  keys_.push_back(block);
  blocks_.push_back(std::make_unique<std::uint32_t[]>(n));  // zero: OutOfView
  if (keys_.size() == 1) {
    block_lo_ = block_hi_ = block;
  } else {
    block_lo_ = block_lo_.cwiseMin(block);
    block_hi_ = block_hi_.cwiseMax(block);
  }
}

void SparseGridMap::integrate(const DepthFrame& frame) {
  detail::check_depth_frame(frame);
  const int E = sparse_.block_edge;
  const std::size_t cells_per_block = static_cast<std::size_t>(E) * E * E;
  const double res = resolution_;
  const float tol = static_cast<float>(options_.tolerance_m > 0 ? options_.tolerance_m : res);
  const double z_min = options_.band_near_m, z_max = options_.band_far_m;
  const detail::FrameTraversal t(frame, Eigen::Vector3d::Constant(0.5 * res), res, z_min, z_max,
                                 tol, options_.simd);

  // The blocks of the frustum's bounding box between the band's depths (pixel edges with a
  // pixel of margin), within the clip box.
  const PinholeCamera& c = frame.camera;
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
  for (const double z : {z_min, z_max}) {
    for (const double u : {-1.0, c.width_px + 0.0}) {
      for (const double v : {-1.0, c.height_px + 0.0}) {
        const Eigen::Vector3d p = frame.X_WC * Eigen::Vector3d((u - c.cx_px) / c.fx_px * z,
                                                               (v - c.cy_px) / c.fy_px * z, z);
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
      }
    }
  }
  LatticeKey cell_lo = lattice_key(lo, res) - LatticeKey::Ones();
  LatticeKey cell_hi = lattice_key(hi, res) + LatticeKey::Ones();
  cell_lo = cell_lo.cwiseMax(clip_lo_);
  cell_hi = cell_hi.cwiseMin(clip_hi_);
  last_updated_ = 0;
  std::vector<LatticeKey> candidates;
  if ((cell_lo.array() <= cell_hi.array()).all()) {
    LatticeKey b_lo, b_hi;
    for (int a = 0; a < 3; ++a) {
      b_lo[a] = floor_div(cell_lo[a], E);
      b_hi[a] = floor_div(cell_hi[a], E);
    }
    constexpr int kKeyLimit = (1 << 20) - 1;
    if ((b_lo.array() < -kKeyLimit).any() || (b_hi.array() > kKeyLimit).any()) {
      throw InputError("sparse map: the view reaches past " +
                       format_number(kKeyLimit * E * res / 1000.0) +
                       " km from the world origin (the reach of the block keys)");
    }
    const double boxes = (b_hi - b_lo + LatticeKey::Ones()).cast<double>().prod();
    if (boxes > 1e8) {
      throw InputError("sparse map: a view spans " + format_number(boxes) + " blocks (band " +
                       format_number(z_min) + " to " + format_number(z_max) + " m at " +
                       format_number(res) + " m); narrow the band or coarsen the cells");
    }
    for (int z = b_lo.z(); z <= b_hi.z(); ++z) {
      for (int y = b_lo.y(); y <= b_hi.y(); ++y) {
        for (int x = b_lo.x(); x <= b_hi.x(); ++x) {
          const LatticeKey b(x, y, z);
          const LatticeKey first = (b * E).cwiseMax(clip_lo_);
          const LatticeKey last = (b * E + LatticeKey::Constant(E - 1)).cwiseMin(clip_hi_);
          if ((first.array() > last.array()).any()) continue;
          if (t.may_see_box(first, last)) candidates.push_back(b);
        }
      }
    }
  }
  // The memory guard, before anything changes: every candidate not yet stored may be needed.
  std::int64_t new_blocks = 0;
  for (const LatticeKey& b : candidates) new_blocks += find(b) < 0;
  if (block_count() + new_blocks > sparse_.max_blocks) {
    throw InputError("sparse map: this view could grow the map to " +
                     std::to_string(block_count() + new_blocks) + " blocks, past max blocks " +
                     std::to_string(sparse_.max_blocks) + " (" +
                     std::to_string(sparse_.max_blocks *
                                    static_cast<std::int64_t>(cells_per_block) * 4 / (1 << 20)) +
                     " MiB)");
  }
  const bool avx2 = options_.simd && detail::cpu_has_avx2_fma();
  const int threads = std::max(1, options_.threads);
  std::int64_t updated_total = 0;
  std::vector<std::int64_t> labelled;
  std::vector<std::int64_t> slot;
  for (std::size_t pass = 0; pass < candidates.size(); pass += kBlocksPerPass) {
    const int n = static_cast<int>(std::min<std::size_t>(kBlocksPerPass, candidates.size() - pass));
    codes_.assign(static_cast<std::size_t>(n) * cells_per_block, detail::kSkip);
    labelled.assign(static_cast<std::size_t>(n), 0);
    // 1. The codes of every candidate block (in parallel: nothing shared is written), a row of
    // cells at a time across each run of consecutive blocks along x, so that rows are long (as
    // the dense grid's) and each cell is projected once.
    std::vector<std::pair<int, int>> runs;  // [first, last] candidates of the pass
    for (int ci = 0; ci < n; ++ci) {
      const LatticeKey& b = candidates[pass + static_cast<std::size_t>(ci)];
      if (!runs.empty()) {
        const LatticeKey& p = candidates[pass + static_cast<std::size_t>(runs.back().second)];
        if (p.y() == b.y() && p.z() == b.z() && p.x() + 1 == b.x()) {
          runs.back().second = ci;
          continue;
        }
      }
      runs.emplace_back(ci, ci);
    }
    parallel_rows(static_cast<int>(runs.size()), threads, [&](int r0, int r1) {
      std::vector<std::uint8_t> row;
      for (int r = r0; r < r1; ++r) {
        const int c_first = runs[static_cast<std::size_t>(r)].first;
        const int c_last = runs[static_cast<std::size_t>(r)].second;
        const LatticeKey b0 = candidates[pass + static_cast<std::size_t>(c_first)];
        const int bx_last = b0.x() + (c_last - c_first);
        const int i_first = std::max(b0.x() * E, clip_lo_.x());
        const int i_last = std::min(bx_last * E + E - 1, clip_hi_.x());
        row.resize(static_cast<std::size_t>(i_last - i_first) + 3);
        for (int kl = 0; kl < E; ++kl) {
          const int k = b0.z() * E + kl;
          if (k < clip_lo_.z() || k > clip_hi_.z()) continue;
          for (int jl = 0; jl < E; ++jl) {
            const int j = b0.y() * E + jl;
            if (j < clip_lo_.y() || j > clip_hi_.y()) continue;
            int r_lo = 0, r_hi = 0;
            if (!t.row(i_first, i_last, j, k, row.data(), &r_lo, &r_hi)) continue;
            // Each block's share of the row.
            for (int ci = c_first + std::max(0, floor_div(r_lo, E) - b0.x()); ci <= c_last; ++ci) {
              const int bx = b0.x() + (ci - c_first);
              const int s_lo = std::max(r_lo, bx * E), s_hi = std::min(r_hi, bx * E + E - 1);
              if (s_lo > s_hi) break;  // past the row's end
              const std::uint8_t* src = row.data() + (s_lo - r_lo);
              const int len = s_hi - s_lo + 1;
              labelled[static_cast<std::size_t>(ci)] += detail::count_labelled(src, len);
              std::memcpy(codes_.data() + static_cast<std::size_t>(ci) * cells_per_block +
                              static_cast<std::size_t>((s_lo - bx * E) + E * (jl + E * kl)),
                          src, static_cast<std::size_t>(len));
            }
          }
        }
      }
    });
    // 2. Storage for the blocks that a view labels, in the candidates' order (deterministic).
    slot.assign(static_cast<std::size_t>(n), -1);
    for (int ci = 0; ci < n; ++ci) {
      if (labelled[static_cast<std::size_t>(ci)] == 0) continue;
      const LatticeKey& b = candidates[pass + static_cast<std::size_t>(ci)];
      std::int64_t at = find(b);
      if (at < 0) {
        add_block(b);
        at = block_count() - 1;
      }
      slot[static_cast<std::size_t>(ci)] = at;
      updated_total += labelled[static_cast<std::size_t>(ci)];
    }
    // 3. The paper's accumulation, block by block.
    parallel_rows(n, threads, [&](int c0, int c1) {
      for (int ci = c0; ci < c1; ++ci) {
        const std::int64_t at = slot[static_cast<std::size_t>(ci)];
        if (at < 0) continue;
        const std::uint8_t* codes = codes_.data() + static_cast<std::size_t>(ci) * cells_per_block;
        std::uint32_t* cells = blocks_[static_cast<std::size_t>(at)].get();
        if (avx2) {
          detail::accumulate_row_avx2(codes, cells, static_cast<int>(cells_per_block));
        } else {
          detail::accumulate_row_generic(codes, cells, static_cast<int>(cells_per_block));
        }
      }
    });
  }
  last_updated_ = updated_total;
  ++frames_;
}

GridSpec SparseGridMap::bounds() const {
  GridSpec g;
  g.resolution = resolution_;
  const int E = sparse_.block_edge;
  if (keys_.empty()) {
    g.size.setZero();
    return g;
  }
  for (int a = 0; a < 3; ++a) {
    g.origin[a] = (block_lo_[a] * static_cast<double>(E) + 0.5) * resolution_;
    g.size[a] = (block_hi_[a] - block_lo_[a] + 1) * E;
  }
  return g;
}

bool SparseGridMap::find_block(const CellKey& k, CellBlockView* out) const {
  if (keys_.empty()) return false;
  const int E = sparse_.block_edge;
  const LatticeKey l = LatticeKey(k.i, k.j, k.k) + block_lo_ * E;
  const LatticeKey b(floor_div(l.x(), E), floor_div(l.y(), E), floor_div(l.z(), E));
  const std::int64_t at = find(b);
  if (at < 0) return false;
  const LatticeKey first = (b - block_lo_) * E;
  out->first = CellKey{first.x(), first.y(), first.z()};
  out->size = Eigen::Vector3i::Constant(E);
  out->cells = blocks_[static_cast<std::size_t>(at)].get();
  return true;
}

void SparseGridMap::for_each_block(const std::function<void(const CellBlockView&)>& visit) const {
  const int E = sparse_.block_edge;
  for (std::size_t b = 0; b < keys_.size(); ++b) {
    const LatticeKey first = (keys_[b] - block_lo_) * E;
    CellBlockView v;
    v.first = CellKey{first.x(), first.y(), first.z()};
    v.size = Eigen::Vector3i::Constant(E);
    v.cells = blocks_[b].get();
    visit(v);
  }
}

std::uint32_t SparseGridMap::raw_at_lattice(const LatticeKey& key) const {
  const int E = sparse_.block_edge;
  const LatticeKey b(floor_div(key.x(), E), floor_div(key.y(), E), floor_div(key.z(), E));
  const std::int64_t at = find(b);
  if (at < 0) return 0;
  const LatticeKey l = key - b * E;
  return blocks_[static_cast<std::size_t>(at)]
                [static_cast<std::size_t>(l.x() + E * (l.y() + E * l.z()))];
}

LatticeKey SparseGridMap::lattice_key_of(const Eigen::Vector3d& p_W) const {
  return lattice_key(p_W, resolution_);
}

std::size_t SparseGridMap::memory_bytes() const {
  const std::size_t E = static_cast<std::size_t>(sparse_.block_edge);
  // Cells, the block tables, the hash (buckets and nodes of about 32 bytes), the allocator's 16
  // bytes a block, and the scratch codes.
  return keys_.size() * (E * E * E * 4 + 16) + keys_.capacity() * sizeof(LatticeKey) +
         blocks_.capacity() * sizeof(void*) + index_.bucket_count() * sizeof(void*) +
         index_.size() * 32 + codes_.capacity();
}

void SparseGridMap::save(const std::string& path) const {
  const std::size_t E = static_cast<std::size_t>(sparse_.block_edge);
  const std::size_t block_bytes = E * E * E * sizeof(std::uint32_t);
  // The blocks are written straight from memory (no copy of the map): a first pass for the CRC.
  auto key_bytes = [&](std::size_t b) {
    std::string k;
    for (int a = 0; a < 3; ++a) detail::put(&k, static_cast<std::int32_t>(keys_[b][a]));
    return k;
  };
  std::uint32_t crc = 0;
  for (std::size_t b = 0; b < keys_.size(); ++b) {
    const std::string k = key_bytes(b);
    crc = detail::crc32_of(k.data(), k.size(), crc);
    crc = detail::crc32_of(blocks_[b].get(), block_bytes, crc);
  }
  std::string head;
  head.append(detail::kMapFileMagic, sizeof(detail::kMapFileMagic));
  detail::put(&head, detail::kSparseMapFileVersion);
  detail::put(&head, resolution_);
  detail::put(&head, options_.band_near_m);
  detail::put(&head, options_.band_far_m);
  detail::put(&head, options_.p_thd_pct);
  detail::put(&head, options_.tolerance_m);
  detail::put(&head, static_cast<std::int64_t>(frames_));
  detail::put(&head, static_cast<std::int32_t>(sparse_.block_edge));
  for (int a = 0; a < 3; ++a) detail::put(&head, sparse_.clip_min[a]);
  for (int a = 0; a < 3; ++a) detail::put(&head, sparse_.clip_max[a]);
  detail::put(&head, static_cast<std::int64_t>(sparse_.max_blocks));
  detail::put(&head, static_cast<std::uint64_t>(keys_.size()));
  detail::put(&head, crc);
  write_file_atomically(path, [&](const std::string& tmp) {
    std::ofstream f(tmp, std::ios::binary);
    f.write(head.data(), static_cast<std::streamsize>(head.size()));
    for (std::size_t b = 0; b < keys_.size() && f; ++b) {
      const std::string k = key_bytes(b);
      f.write(k.data(), static_cast<std::streamsize>(k.size()));
      f.write(reinterpret_cast<const char*>(blocks_[b].get()),
              static_cast<std::streamsize>(block_bytes));
    }
    f.close();
    return !f.fail();
  });
}

SparseGridMap SparseGridMap::parse(const std::string& in, const std::string& path) {
  if (detail::map_file_version(in) != detail::kSparseMapFileVersion)
    throw InputError("not a sparse gridwalk map file: " + path);
  std::size_t at = sizeof(detail::kMapFileMagic) + 4;
  double resolution = 0;
  MapOptions o;
  SparseMapOptions so;
  std::int64_t frames = 0, max_blocks = 0;
  std::int32_t edge = 0;
  std::uint64_t count = 0;
  std::uint32_t crc = 0;
  bool ok = detail::get(in, &at, &resolution) && detail::get(in, &at, &o.band_near_m) &&
            detail::get(in, &at, &o.band_far_m) && detail::get(in, &at, &o.p_thd_pct) &&
            detail::get(in, &at, &o.tolerance_m) && detail::get(in, &at, &frames) &&
            detail::get(in, &at, &edge);
  for (int a = 0; a < 3; ++a) ok = ok && detail::get(in, &at, &so.clip_min[a]);
  for (int a = 0; a < 3; ++a) ok = ok && detail::get(in, &at, &so.clip_max[a]);
  ok = ok && detail::get(in, &at, &max_blocks) && detail::get(in, &at, &count) &&
       detail::get(in, &at, &crc);
  if (!ok) throw InputError("truncated map file header: " + path);
  so.block_edge = edge;
  so.max_blocks = max_blocks;
  std::optional<SparseGridMap> m;
  try {
    m.emplace(SparseGridMap(resolution, o, so));
  } catch (const InputError& e) {
    throw InputError("map file " + path + ": " + e.what());
  }
  if (frames < 0 || count > static_cast<std::uint64_t>(max_blocks)) {
    throw InputError("map file " + path + " is inconsistent: " + std::to_string(count) +
                     " blocks (max " + std::to_string(max_blocks) + "), " + std::to_string(frames) +
                     " frames");
  }
  const std::size_t E = static_cast<std::size_t>(edge);
  const std::size_t block_bytes = E * E * E * sizeof(std::uint32_t);
  if (in.size() - at != count * (12 + block_bytes)) {
    throw InputError("truncated map file: " + path + " (" + std::to_string(in.size() - at) +
                     " of " + std::to_string(count * (12 + block_bytes)) + " block bytes)");
  }
  if (detail::crc32_of(in.data() + at, in.size() - at) != crc)
    throw InputError("map file " + path + " is corrupt (CRC mismatch)");
  for (std::uint64_t b = 0; b < count; ++b) {
    std::int32_t k[3] = {0, 0, 0};
    for (int a = 0; a < 3; ++a) detail::get(in, &at, &k[a]);
    const LatticeKey key(k[0], k[1], k[2]);
    if ((key.array().abs() >= (1 << 20)).any() || m->find(key) >= 0) {
      throw InputError("map file " + path + " is inconsistent: block " + std::to_string(b) +
                       " has key " + std::to_string(k[0]) + "," + std::to_string(k[1]) + "," +
                       std::to_string(k[2]) + " (out of range or repeated)");
    }
    m->add_block(key);
    std::memcpy(m->blocks_.back().get(), in.data() + at, block_bytes);
    at += block_bytes;
  }
  m->frames_ = frames;
  return std::move(*m);
}

}  // namespace gridwalk::map
