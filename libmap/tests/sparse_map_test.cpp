#include "gridwalk/map/sparse_map.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <random>

#include "gridwalk/core/atomic_file.hpp"
#include "gridwalk/core/error.hpp"
#include "gridwalk/map/dense_map.hpp"
#include "gridwalk/map/map_compare.hpp"
#include "gridwalk/map/map_export.hpp"
#include "gridwalk/map/octomap_layer.hpp"
#include "gridwalk/stereo/point_cloud.hpp"

namespace gridwalk::map {
namespace {

namespace fs = std::filesystem;
constexpr float kInf = std::numeric_limits<float>::infinity();

// A camera at `position` with yaw `yaw` about world z and pitch `pitch` down (0: along +x).
Eigen::Isometry3d camera(const Eigen::Vector3d& position, double yaw, double pitch = 0) {
  Eigen::Matrix3d forward;  // camera x right = -y, y down = -z, z forward = +x
  forward << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
               Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()).toRotationMatrix() * forward;
  X.translation() = position;
  return X;
}

// A depth image with something in every class: a slanted surface (depth varying by row and
// column), pixels with no range, free-only lines of sight (negative depths), random per pixel.
DepthFrame random_frame(const Eigen::Isometry3d& X_WC, std::mt19937* rng) {
  DepthFrame f;
  f.camera = PinholeCamera{150, 150, 79.5, 59.5, 160, 120};
  f.depth_m = cv::Mat1f(120, 160);
  std::uniform_real_distribution<double> u(0, 1);
  const double a = 2.0 + 2.0 * u(*rng), bx = 0.01 * (u(*rng) - 0.5), by = 0.01 * (u(*rng) - 0.5);
  for (int y = 0; y < 120; ++y) {
    for (int x = 0; x < 160; ++x) {
      const double r = u(*rng);
      double z = a + bx * (x - 80) + by * (y - 60) + 0.01 * u(*rng);
      if (r < 0.05) z = kInf;
      if (r > 0.95) z = -z;  // free up to there
      f.depth_m(y, x) = static_cast<float>(z);
    }
  }
  f.X_WC = X_WC;
  return f;
}

std::vector<DepthFrame> frames_around(int n, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<DepthFrame> out;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d p(0.3 * i + 0.2 * u(rng), 0.3 * u(rng), 1.0 + 0.2 * u(rng));
    out.push_back(random_frame(camera(p, 0.4 * u(rng), 0.2 * u(rng)), &rng));
  }
  return out;
}

// Every cell of the dense grid equals the sparse map's cell of the same lattice key.
std::int64_t mismatches(const DenseGridMap& dense, const SparseGridMap& sparse) {
  const GridSpec& g = dense.spec();
  std::int64_t bad = 0;
  for (std::int64_t i = 0; i < g.cell_count(); ++i)
    bad += dense.raw()[static_cast<std::size_t>(i)] !=
           sparse.raw_at_lattice(sparse.lattice_key_of(g.center(i)));
  return bad;
}

TEST(SparseMapTest, LabelsAndCountsEqualTheDenseMapCellForCell) {
  const GridSpec g =
      GridSpec::from_bounds(Eigen::Vector3d(0.5, -2.0, -0.5), Eigen::Vector3d(6.0, 2.0, 2.5), 0.05);
  MapOptions o;
  o.band_near_m = 1.0;
  o.band_far_m = 5.0;
  DenseGridMap dense(g, o);
  SparseGridMap sparse(g.resolution, o);
  std::int64_t updated_dense = 0, updated_sparse = 0;
  for (const DepthFrame& f : frames_around(8, 7)) {
    dense.integrate(f);
    sparse.integrate(f);
    updated_dense += dense.last_updated_cells();
    updated_sparse += sparse.last_updated_cells();
  }
  const MapStats s = dense.stats();
  ASSERT_GT(s.occupied, 1000);
  ASSERT_GT(s.free, 10000);
  ASSERT_GT(s.hidden, 1000);
  ASSERT_GT(s.unknown, 100);
  EXPECT_EQ(mismatches(dense, sparse), 0);
  // The sparse map also holds what the views reached outside the box.
  EXPECT_GT(updated_sparse, updated_dense);
  EXPECT_GT(sparse.stats().observed, s.observed);
  // Thread counts and kernels do not change a bit of it.
  for (const auto& [threads, simd] : {std::pair{3, true}, std::pair{1, false}}) {
    MapOptions o2 = o;
    o2.threads = threads;
    o2.simd = simd;
    SparseGridMap other(g.resolution, o2);
    for (const DepthFrame& f : frames_around(8, 7)) other.integrate(f);
    EXPECT_EQ(other.block_count(), sparse.block_count());
    std::int64_t differ = 0;
    sparse.for_each_block([&](const CellBlockView& b) {
      const std::int64_t n = 16 * 16 * 16;
      CellBlockView ob;
      ASSERT_TRUE(other.find_block(b.first, &ob));
      for (std::int64_t i = 0; i < n; ++i) differ += b.cells[i] != ob.cells[i];
    });
    EXPECT_EQ(differ, 0) << threads << " threads, simd " << simd;
  }
}

// A window of either layout over a box is the dense map of that box, cell for cell: the dense map
// of the same views over a box that reaches beyond what the views stored (OutOfView there), and
// a window of the dense map over a part of it.
TEST(SparseMapTest, AWindowOverABoxIsTheDenseMapOfThatBox) {
  MapOptions o;
  o.band_near_m = 1.0;
  o.band_far_m = 5.0;
  SparseGridMap sparse(0.05, o);
  const GridSpec g =
      GridSpec::from_bounds(Eigen::Vector3d(-1.0, -3.0, -0.5), Eigen::Vector3d(9.0, 2.0, 2.5), 0.05);
  DenseGridMap dense(g, o);
  for (const DepthFrame& f : frames_around(8, 11)) {
    sparse.integrate(f);
    dense.integrate(f);
  }
  const DenseGridMap w = DenseGridMap::window(sparse, g);
  EXPECT_EQ(w.spec().size, g.size);
  EXPECT_EQ(w.frames(), 8);
  EXPECT_EQ(w.raw(), dense.raw());
  ASSERT_GT(w.stats().occupied, 1000);
  // Cells of the box the sparse map never stored are OutOfView, as in the dense map.
  EXPECT_GT(w.stats().out_of_view, 0);
  EXPECT_EQ(w.stats().out_of_view, dense.stats().out_of_view);
  // A part of the dense map, its cells checked one by one against the whole.
  const GridSpec part =
      GridSpec::from_bounds(Eigen::Vector3d(2.0, -1.0, 0.0), Eigen::Vector3d(4.0, 1.5, 1.0), 0.05);
  const DenseGridMap p = DenseGridMap::window(dense, part);
  std::int64_t differ = 0;
  for (std::int64_t i = 0; i < part.cell_count(); ++i) {
    CellKey k;
    ASSERT_TRUE(g.key_of(part.center(i), &k));
    differ += p.raw()[static_cast<std::size_t>(i)] != dense.raw()[static_cast<std::size_t>(g.index(k))];
  }
  EXPECT_EQ(differ, 0);
  EXPECT_GT(p.stats().observed, 100);
  // A box off the lattice is refused, named.
  GridSpec off = part;
  off.origin.x() += 0.01;
  try {
    (void)DenseGridMap::window(sparse, off);
    ADD_FAILURE() << "an off-lattice window was taken";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("not on the map's lattice"), std::string::npos) << e.what();
  }
}

TEST(SparseMapTest, MemoryOnlyWhereViewsUpdatedCells) {
  // A camera walking 10 m along x, then turning left and 10 m along y: a box around the path
  // is 11 x 14 m; the map stores only the blocks that some view labelled.
  MapOptions o;
  o.band_near_m = 1.0;
  o.band_far_m = 3.0;
  SparseGridMap m(0.05, o, SparseMapOptions{8});
  std::mt19937 rng(3);
  std::int64_t labelled_sum = 0;
  for (int i = 0; i < 20; ++i) {
    const Eigen::Vector3d p = i < 10 ? Eigen::Vector3d(i, 0, 1) : Eigen::Vector3d(10, i - 10, 1);
    m.integrate(random_frame(camera(p, i < 10 ? 0.0 : M_PI / 2), &rng));
    labelled_sum += m.last_updated_cells();
  }
  const MapStats s = m.stats();
  const std::int64_t in_view = s.cells - s.out_of_view;
  EXPECT_EQ(s.cells, m.block_count() * 512);
  // Every block holds a labelled cell.
  std::int64_t empty_blocks = 0;
  m.for_each_block([&](const CellBlockView& b) {
    bool any = false;
    for (int i = 0; i < 512; ++i) any = any || cell::state(b.cells[i]) != CellState::kOutOfView;
    empty_blocks += !any;
  });
  EXPECT_EQ(empty_blocks, 0);
  // The frustum (56 x 44 deg) between 1 and 3 m is 7.4 m^3 = 59,000 cells at 5 cm a view;
  // the views overlap, and a block on the frustum's edge is partly outside.
  EXPECT_GT(in_view, 20 * 59000 / 4);
  EXPECT_LT(in_view, 20 * 59000);
  EXPECT_GE(labelled_sum, in_view);
  EXPECT_LT(static_cast<double>(s.cells), 2.5 * static_cast<double>(in_view));
  const GridSpec b = m.bounds();
  EXPECT_LT(static_cast<double>(s.cells), 0.5 * static_cast<double>(b.cell_count()));
  EXPECT_NEAR(b.min_corner().x(), 0.8, 0.41);   // 1 m ahead of the first view
  EXPECT_NEAR(b.max_corner().x(), 12.0, 0.41);  // 3 m ahead of the last view along x
  EXPECT_NEAR(b.max_corner().y(), 12.2, 0.41);  // 3 m ahead of the last view
  const double bytes = static_cast<double>(m.memory_bytes());
  EXPECT_GT(bytes, 4.0 * static_cast<double>(s.cells));
  EXPECT_LT(bytes, 4.0 * static_cast<double>(s.cells) * 1.1 + (8 << 20));
}

TEST(SparseMapTest, TheClipBoxKeepsCellsOutsideUnstored) {
  const GridSpec g =
      GridSpec::from_bounds(Eigen::Vector3d(1.0, -1.0, 0.0), Eigen::Vector3d(4.0, 1.0, 1.5), 0.05);
  MapOptions o;
  o.band_near_m = 1.0;
  SparseMapOptions so;
  so.clip_min = g.min_corner();
  so.clip_max = g.max_corner();
  DenseGridMap dense(g, o);
  SparseGridMap clipped(g.resolution, o, so);
  for (const DepthFrame& f : frames_around(5, 11)) {
    dense.integrate(f);
    clipped.integrate(f);
  }
  EXPECT_EQ(mismatches(dense, clipped), 0);
  EXPECT_EQ(clipped.stats().observed, dense.stats().observed);
  EXPECT_EQ(clipped.stats().hidden, dense.stats().hidden);
  EXPECT_EQ(clipped.stats().unknown, dense.stats().unknown);
}

TEST(SparseMapTest, ExportsHoldTheSameCellsAsTheDenseMap) {
  const fs::path dir = fs::temp_directory_path() / "gridwalk_sparse_export_test";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const GridSpec g =
      GridSpec::from_bounds(Eigen::Vector3d(0.5, -2.0, -0.5), Eigen::Vector3d(6.0, 2.0, 2.5), 0.05);
  MapOptions o;
  o.band_near_m = 1.0;
  o.band_far_m = 5.0;
  SparseMapOptions so;
  so.clip_min = g.min_corner();
  so.clip_max = g.max_corner();
  DenseGridMap dense(g, o);
  SparseGridMap sparse(g.resolution, o, so);
  for (const DepthFrame& f : frames_around(4, 5)) {
    dense.integrate(f);
    sparse.integrate(f);
  }
  const MapStats s = dense.stats();
  const MapStats ss = sparse.stats();
  EXPECT_EQ(ss.occupied, s.occupied);
  EXPECT_EQ(ss.free, s.free);
  write_octree((dir / "sparse.bt").string(), sparse);
  write_octree((dir / "dense.bt").string(), dense);
  const OctoMapLayer a = OctoMapLayer::load((dir / "sparse.bt").string());
  const Agreement ag = compare_maps(g, occupancy_of(dense),
                                    [&](const Eigen::Vector3d& p) { return a.occupancy_at(p); });
  EXPECT_EQ(ag.occupied_jaccard, 1.0);
  EXPECT_EQ(ag.known_agreement, 1.0);
  EXPECT_EQ(read_file((dir / "sparse.bt").string()), read_file((dir / "dense.bt").string()));
  write_occupied_pcd((dir / "occupied.pcd").string(), sparse);
  EXPECT_EQ(static_cast<std::int64_t>(stereo::read_pcd((dir / "occupied.pcd").string()).size()),
            s.occupied);
  // A slice through the sparse map's bounds: one pixel per cell, coloured as the dense one.
  const GridSpec b = sparse.bounds();
  const cv::Mat3b top = map_slice(sparse, 2, b.size.z() / 2, 1);
  EXPECT_EQ(top.rows, b.size.x());
  EXPECT_EQ(top.cols, b.size.y());
  const Eigen::Vector3d probe = b.center(CellKey{b.size.x() / 2, b.size.y() / 2, b.size.z() / 2});
  CellKey dk;
  ASSERT_TRUE(g.key_of(probe, &dk));
  EXPECT_EQ(top(b.size.x() - 1 - b.size.x() / 2, b.size.y() - 1 - b.size.y() / 2),
            occupancy_colour(dense.raw()[static_cast<std::size_t>(g.index(dk))], 80));
  fs::remove_all(dir);
}

TEST(SparseMapFileTest, SaveLoadResumesBitForBitAndRejectsBadFiles) {
  const fs::path dir = fs::temp_directory_path() / "gridwalk_sparse_file_test";
  fs::remove_all(dir);
  fs::create_directories(dir);
  MapOptions o;
  o.band_near_m = 1.0;
  const std::vector<DepthFrame> frames = frames_around(4, 9);
  SparseGridMap straight(0.05, o), first(0.05, o);
  for (const DepthFrame& f : frames) straight.integrate(f);
  for (int i = 0; i < 2; ++i) first.integrate(frames[static_cast<std::size_t>(i)]);
  const std::string path = (dir / "map.gwm").string();
  first.save(path);
  std::unique_ptr<GridMap> resumed = load_grid_map(path);
  ASSERT_EQ(resumed->layout(), MapLayout::kSparse);
  EXPECT_EQ(resumed->frames(), 2);
  for (int i = 2; i < 4; ++i) resumed->integrate(frames[static_cast<std::size_t>(i)]);
  const std::string whole = (dir / "whole.gwm").string(), again = (dir / "again.gwm").string();
  straight.save(whole);
  resumed->save(again);
  EXPECT_EQ(read_file(whole), read_file(again));

  const std::string bytes = read_file(path);
  auto rejected = [&](const std::string& content, const std::string& needle) {
    write_bytes_atomically(path, content);
    try {
      load_grid_map(path);
    } catch (const InputError& e) {
      if (std::string(e.what()).find(needle) != std::string::npos) return true;
      ADD_FAILURE() << e.what();
    }
    return false;
  };
  std::string corrupt = bytes;
  corrupt[corrupt.size() - 3] ^= 0x5A;
  EXPECT_TRUE(rejected(corrupt, "CRC"));
  EXPECT_TRUE(rejected(bytes.substr(0, bytes.size() - 8), "truncated"));
  EXPECT_TRUE(rejected(bytes.substr(0, 40), "truncated"));
  std::string edge = bytes;
  edge[8 + 4 + 6 * 8] = 5;  // block edge 5
  EXPECT_TRUE(rejected(edge, "block edge = 5"));
  // The dense reader names a sparse file for what it is.
  write_bytes_atomically(path, bytes);
  try {
    DenseGridMap::load(path);
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("sparse map"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

TEST(SparseMapTest, RefusesToGrowPastItsBlockLimitAndStaysUnchanged) {
  MapOptions o;
  o.band_near_m = 1.0;
  SparseMapOptions so;
  so.max_blocks = 3;
  SparseGridMap m(0.05, o, so);
  std::mt19937 rng(1);
  try {
    m.integrate(random_frame(camera(Eigen::Vector3d(0, 0, 1), 0), &rng));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("max blocks 3"), std::string::npos) << e.what();
  }
  EXPECT_EQ(m.block_count(), 0);
  EXPECT_EQ(m.frames(), 0);
  try {
    SparseGridMap(0.05, o, SparseMapOptions{12});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("block edge = 12"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace gridwalk::map
