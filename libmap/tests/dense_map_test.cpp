#include "gridwalk/map/dense_map.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>

#include "gridwalk/core/atomic_file.hpp"
#include "gridwalk/core/error.hpp"
#include "gridwalk/map/map_compare.hpp"
#include "gridwalk/map/map_export.hpp"
#include "gridwalk/map/octomap_layer.hpp"
#include "gridwalk/stereo/point_cloud.hpp"

namespace gridwalk::map {
namespace {

namespace fs = std::filesystem;
constexpr float kInf = std::numeric_limits<float>::infinity();

// A camera at `position` looking along world +x (x right = -y, y down = -z).
Eigen::Isometry3d looking_forward(const Eigen::Vector3d& position) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  X.translation() = position;
  return X;
}

// A depth image of a wall facing the camera at camera depth `z_wall` (nothing where `hole`).
DepthFrame wall_frame(double z_wall, const Eigen::Isometry3d& X_WC, cv::Rect hole = cv::Rect()) {
  DepthFrame f;
  f.camera = PinholeCamera{200, 200, 79.5, 59.5, 160, 120};
  f.depth_m = cv::Mat1f(120, 160, static_cast<float>(z_wall));
  if (hole.area() > 0) f.depth_m(hole).setTo(kInf);
  f.X_WC = X_WC;
  return f;
}

// The label of one cell computed directly, in double precision, from the definition.
FrameLabel reference_label(const GridSpec& g, const DepthFrame& f, std::int64_t index) {
  const Eigen::Vector3d p = f.X_WC.inverse() * g.center(index);
  if (p.z() <= 0) return FrameLabel::kOutOfView;
  const double u = f.camera.fx_px * p.x() / p.z() + f.camera.cx_px,
               v = f.camera.fy_px * p.y() / p.z() + f.camera.cy_px;
  const int iu = static_cast<int>(std::floor(u + 0.5)), iv = static_cast<int>(std::floor(v + 0.5));
  if (iu < 0 || iv < 0 || iu >= f.camera.width_px || iv >= f.camera.height_px)
    return FrameLabel::kOutOfView;
  const double Z = f.depth_m(iv, iu);
  if (!std::isfinite(Z)) return FrameLabel::kUnknown;
  if (Z < 0) return p.z() < -Z - g.resolution ? FrameLabel::kVacant : FrameLabel::kUnknown;
  if (std::abs(Z - p.z()) < g.resolution) return FrameLabel::kOccupied;
  return p.z() < Z ? FrameLabel::kVacant : FrameLabel::kHidden;
}

TEST(DenseMapTest, FrameLabelsMatchTheDefinitionCellByCell) {
  const GridSpec g =
      GridSpec::from_bounds(Eigen::Vector3d(1.0, -1.0, 0.0), Eigen::Vector3d(4.0, 1.0, 2.0), 0.05);
  const DepthFrame f =
      wall_frame(2.5, looking_forward(Eigen::Vector3d(0, 0.1, 1.0)), cv::Rect(60, 40, 30, 20));
  std::vector<FrameLabel> labels;
  DenseGridMap::label_frame(g, f, -1, &labels);
  std::int64_t mismatches = 0, counts[5] = {0, 0, 0, 0, 0};
  for (std::int64_t i = 0; i < g.cell_count(); ++i) {
    const FrameLabel expected = reference_label(g, f, i);
    mismatches += labels[i] != expected;
    ++counts[static_cast<int>(labels[i])];
  }
  // float vs double rounding may move a cell that sits on a pixel or depth boundary.
  EXPECT_LE(mismatches, g.cell_count() / 10000);
  for (int l = 0; l < 5; ++l)
    EXPECT_GT(counts[l], 0) << frame_label_name(static_cast<FrameLabel>(l));
  // The wall is at x = 2.5: a 2-cell-thick layer (|Z - z| < resolution) of Occupied cells.
  CellKey c;
  ASSERT_TRUE(g.key_of(Eigen::Vector3d(2.5, 0.1 + 0.3, 1.2), &c));
  EXPECT_EQ(labels[g.index(c)], FrameLabel::kOccupied);
  ASSERT_TRUE(g.key_of(Eigen::Vector3d(2.0, 0.1, 1.0), &c));
  EXPECT_EQ(labels[g.index(c)], FrameLabel::kVacant);
  ASSERT_TRUE(g.key_of(Eigen::Vector3d(3.5, 0.1, 1.0), &c));
  EXPECT_EQ(labels[g.index(c)], FrameLabel::kHidden);
}

TEST(DenseMapTest, FreeOnlyLinesOfSightMatchTheDefinitionCellByCell) {
  // A negative depth: nothing before -Z, no surface known (stereo along depth edges).
  const GridSpec g =
      GridSpec::from_bounds(Eigen::Vector3d(1.0, -1.0, 0.0), Eigen::Vector3d(4.0, 1.0, 2.0), 0.05);
  DepthFrame f = wall_frame(3.0, looking_forward(Eigen::Vector3d(0, 0.1, 1.0)));
  f.depth_m(cv::Rect(60, 40, 30, 20)).setTo(-2.0f);
  std::vector<FrameLabel> labels;
  DenseGridMap::label_frame(g, f, -1, &labels);
  std::int64_t mismatches = 0;
  for (std::int64_t i = 0; i < g.cell_count(); ++i)
    mismatches += labels[i] != reference_label(g, f, i);
  EXPECT_LE(mismatches, g.cell_count() / 10000);
  // Pixel (75, 50) looks 0.075 left and 0.05 up per metre of depth.
  CellKey c;
  ASSERT_TRUE(g.key_of(Eigen::Vector3d(1.5, 0.1 + 0.075 * 1.5 + 0.01, 1.0 + 0.05 * 1.5), &c));
  EXPECT_EQ(labels[g.index(c)], FrameLabel::kVacant);
  ASSERT_TRUE(g.key_of(Eigen::Vector3d(2.5, 0.1 + 0.075 * 2.5 + 0.01, 1.0 + 0.05 * 2.5), &c));
  EXPECT_EQ(labels[g.index(c)], FrameLabel::kUnknown);  // beyond the free part: no evidence
  // The same in the map, with both kernels.
  for (bool simd : {true, false}) {
    MapOptions o;
    o.band_near_m = 0.5;
    o.simd = simd;
    DenseGridMap m(g, o);
    m.integrate(f);
    ASSERT_TRUE(g.key_of(Eigen::Vector3d(1.5, 0.1 + 0.075 * 1.5 + 0.01, 1.0 + 0.05 * 1.5), &c));
    EXPECT_EQ(m.occupancy(g.index(c)), Occupancy::kFree) << simd;
    ASSERT_TRUE(g.key_of(Eigen::Vector3d(2.5, 0.1 + 0.075 * 2.5 + 0.01, 1.0 + 0.05 * 2.5), &c));
    EXPECT_EQ(m.state(g.index(c)), CellState::kUnknown) << simd;
  }
}

class AccumulationTest : public ::testing::Test {
 protected:
  // One column of cells along the optical axis, 1.5 m to 3.5 m ahead.
  AccumulationTest()
      : spec_(GridSpec::from_bounds(Eigen::Vector3d(1.5, -0.02, 0.98),
                                    Eigen::Vector3d(3.5, 0.02, 1.02), 0.02)),
        X_(looking_forward(Eigen::Vector3d(0, 0, 1.0))) {}
  std::int64_t cell_at(double x) const {
    CellKey c;
    EXPECT_TRUE(spec_.key_of(Eigen::Vector3d(x, 0, 1.0), &c));
    return spec_.index(c);
  }
  GridSpec spec_;
  Eigen::Isometry3d X_;
};

TEST_F(AccumulationTest, ThePapersPrecedenceRules) {
  MapOptions o;
  o.band_near_m = 1.0;
  o.band_far_m = 10.0;
  DenseGridMap m(spec_, o);
  const std::int64_t near = cell_at(2.01), wall = cell_at(3.01), far = cell_at(3.31);
  EXPECT_EQ(m.state(wall), CellState::kOutOfView);
  m.integrate(wall_frame(2.5, X_, cv::Rect(0, 0, 160, 120)));  // no range anywhere
  EXPECT_EQ(m.state(near), CellState::kUnknown);
  m.integrate(wall_frame(2.0, X_));  // a wall at 2 m: the far cells are behind it
  EXPECT_EQ(m.state(far), CellState::kUnknown) << "Unknown is not overwritten by Hidden";
  EXPECT_EQ(m.state(near), CellState::kObserved);
  EXPECT_EQ(m.cnt_o(near), 1u);
  m.integrate(wall_frame(3.0, X_));
  m.integrate(wall_frame(3.0, X_));
  EXPECT_EQ(m.state(wall), CellState::kObserved);
  EXPECT_EQ(m.cnt_o(wall), 2u);
  EXPECT_EQ(m.cnt_v(near), 2u);  // in front of the wall at 3 m: vacant twice
  EXPECT_NEAR(m.probability_pct(near), 100.0 / 3, 1e-9);
  m.integrate(wall_frame(2.5, X_, cv::Rect(0, 0, 160, 120)));
  EXPECT_EQ(m.state(near), CellState::kObserved) << "Observed is never lost";
  EXPECT_EQ(m.occupancy(near), Occupancy::kFree);
  m.set_p_thd(30);
  EXPECT_EQ(m.occupancy(near), Occupancy::kOccupied);
  EXPECT_EQ(m.frames(), 5);
}

TEST_F(AccumulationTest, HiddenOnlyFromOutOfViewAndOnlyInsideTheBand) {
  MapOptions o;  // the paper's band: 2 m to 4 m
  DenseGridMap m(spec_, o);
  const std::int64_t close = cell_at(1.61), hidden = cell_at(3.31);
  m.integrate(wall_frame(1.7, X_));
  EXPECT_EQ(m.state(close), CellState::kOutOfView) << "1.6 m is outside the 2-4 m band";
  EXPECT_EQ(m.state(hidden), CellState::kHidden);
  m.integrate(wall_frame(3.5, X_));
  EXPECT_EQ(m.state(hidden), CellState::kObserved);
  EXPECT_EQ(m.cnt_v(hidden), 1u);
}

TEST_F(AccumulationTest, CountersHalveBeforeTheyOverflow) {
  MapOptions o;
  o.band_near_m = 1.0;
  DenseGridMap m(spec_, o);
  const std::int64_t wall = cell_at(3.01), near = cell_at(2.01);
  const DepthFrame f = wall_frame(3.0, X_);
  for (int n = 0; n < 32767; ++n) m.integrate(f);
  EXPECT_EQ(m.cnt_o(wall), 32767u);
  EXPECT_EQ(m.cnt_v(near), 32767u);
  m.integrate(f);
  EXPECT_EQ(m.cnt_o(wall), 16385u);  // halved to 16384, then counted
  EXPECT_EQ(m.cnt_v(wall), 0u);
  EXPECT_EQ(m.occupancy(wall), Occupancy::kOccupied);
  EXPECT_EQ(m.bytes_per_cell(), 4u);
}

TEST(DenseMapFileTest, SaveLoadResumesBitForBitAndRejectsBadFiles) {
  const fs::path dir = fs::temp_directory_path() / "gridwalk_map_file_test";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const GridSpec g =
      GridSpec::from_bounds(Eigen::Vector3d(1.0, -1.0, 0.0), Eigen::Vector3d(4.0, 1.0, 2.0), 0.05);
  MapOptions o;
  o.band_near_m = 1.0;
  const Eigen::Isometry3d X1 = looking_forward(Eigen::Vector3d(0, 0.1, 1.0));
  const Eigen::Isometry3d X2 = looking_forward(Eigen::Vector3d(0.3, -0.2, 1.1));
  DenseGridMap straight(g, o), first(g, o);
  straight.integrate(wall_frame(2.5, X1));
  straight.integrate(wall_frame(2.7, X2));
  first.integrate(wall_frame(2.5, X1));
  const std::string path = (dir / "map.gwm").string();
  first.save(path);
  DenseGridMap resumed = DenseGridMap::load(path);
  EXPECT_EQ(resumed.frames(), 1);
  resumed.integrate(wall_frame(2.7, X2));
  EXPECT_EQ(resumed.raw(), straight.raw());
  EXPECT_EQ(resumed.spec().size, g.size);

  std::string bytes = read_file(path);
  auto rejected = [&](const std::string& content, const std::string& needle) {
    write_bytes_atomically(path, content);
    try {
      DenseGridMap::load(path);
    } catch (const InputError& e) {
      return std::string(e.what()).find(needle) != std::string::npos;
    }
    return false;
  };
  std::string corrupt = bytes;
  corrupt[corrupt.size() - 3] ^= 0x5A;
  EXPECT_TRUE(rejected(corrupt, "CRC"));
  EXPECT_TRUE(rejected(bytes.substr(0, bytes.size() - 8), "truncated"));
  EXPECT_TRUE(rejected(bytes.substr(0, 20), "truncated"));
  EXPECT_TRUE(rejected("PNG not a map", "not a gridwalk map"));
  std::string version = bytes;
  version[8] = 9;
  EXPECT_TRUE(rejected(version, "version 9"));
  fs::remove_all(dir);
}

TEST(DenseMapTest, ThreadsAndKernelsGiveIdenticalMaps) {
  const GridSpec g =
      GridSpec::from_bounds(Eigen::Vector3d(1.0, -1.0, 0.0), Eigen::Vector3d(4.0, 1.0, 2.0), 0.04);
  MapOptions o;
  o.band_near_m = 1.0;
  DenseGridMap a(g, o);
  o.threads = 3;
  DenseGridMap b(g, o);
  for (double z : {2.2, 2.6, 3.1}) {
    const DepthFrame f =
        wall_frame(z, looking_forward(Eigen::Vector3d(0, 0.05 * z, 1.0)), cv::Rect(10, 10, 20, 30));
    a.integrate(f);
    b.integrate(f);
  }
  EXPECT_EQ(a.raw(), b.raw());
  o.threads = 1;
  o.simd = false;  // the portable kernel labels and counts alike
  DenseGridMap c(g, o);
  for (double z : {2.2, 2.6, 3.1}) {
    c.integrate(wall_frame(z, looking_forward(Eigen::Vector3d(0, 0.05 * z, 1.0)),
                           cv::Rect(10, 10, 20, 30)));
  }
  EXPECT_EQ(a.raw(), c.raw());
}

TEST(DenseMapTest, OctreeAndPcdExportsHoldTheSameCells) {
  const fs::path dir = fs::temp_directory_path() / "gridwalk_map_export_test";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const GridSpec g =
      GridSpec::from_bounds(Eigen::Vector3d(1.0, -1.0, 0.0), Eigen::Vector3d(4.0, 1.0, 2.0), 0.05);
  MapOptions o;
  o.band_near_m = 1.0;
  DenseGridMap m(g, o);
  m.integrate(
      wall_frame(2.5, looking_forward(Eigen::Vector3d(0, 0.1, 1.0)), cv::Rect(60, 40, 30, 20)));
  const MapStats s = m.stats();
  ASSERT_GT(s.occupied, 100);
  ASSERT_GT(s.free, 1000);
  for (const char* name : {"map.bt", "map.ot"}) {
    const std::string path = (dir / name).string();
    write_octree(path, m);
    const OctoMapLayer back = OctoMapLayer::load(path);
    const Agreement a = compare_maps(
        g, occupancy_of(m), [&](const Eigen::Vector3d& p) { return back.occupancy_at(p); });
    EXPECT_EQ(a.occupied_jaccard, 1.0) << name;
    EXPECT_EQ(a.known_agreement, 1.0) << name;
    const auto unk = static_cast<int>(Occupancy::kUnknown);
    EXPECT_EQ(a.counts[unk][unk], s.cells - s.occupied - s.free) << name;
  }
  write_occupied_pcd((dir / "occupied.pcd").string(), m);
  const auto cloud = stereo::read_pcd((dir / "occupied.pcd").string());
  EXPECT_EQ(static_cast<std::int64_t>(cloud.size()), s.occupied);
  for (const auto& p : cloud.points) EXPECT_NEAR(p.x, 2.5, 0.05);
  const cv::Mat3b top = map_slice(m, 2, g.size.z() / 2, 1);
  EXPECT_EQ(top.rows, g.size.x());
  EXPECT_EQ(top.cols, g.size.y());
  fs::remove_all(dir);
}

TEST(DenseMapTest, RefusesAGridTooLargeForMemoryBeforeAllocating) {
  const GridSpec huge =
      GridSpec::from_bounds(Eigen::Vector3d(0, -50, 0), Eigen::Vector3d(100, 50, 10), 0.01);
  try {
    DenseGridMap m(huge, MapOptions());
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("10001x10001x1001"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace gridwalk::map
