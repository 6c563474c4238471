// Maps of real stereo sequences read in their own layouts, checked against an independent
// source: OpenCV's StereoSGBM points of the same frames, put into the world with the dataset's
// ground-truth poses.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <opencv2/calib3d.hpp>
#include <unordered_set>

#include "gridwalk/map/map_builder.hpp"
#include "gridwalk/stereo/dataset.hpp"
#include "gridwalk/stereo/image_io.hpp"

namespace gridwalk {
namespace {

namespace fs = std::filesystem;

std::string shared(const std::string& relative) {
  const fs::path p = fs::path(GRIDWALK_SHARED_DIR) / "datasets" / relative;
  return fs::exists(p) ? p.string() : "";
}

std::uint64_t pack(const Eigen::Vector3i& k) {
  auto f = [](int v) { return static_cast<std::uint64_t>(v + (1 << 20)) & 0x1FFFFFu; };
  return f(k.x()) | (f(k.y()) << 21) | (f(k.z()) << 42);
}

bool near_any(const std::unordered_set<std::uint64_t>& set, const Eigen::Vector3i& k, int r) {
  for (int dz = -r; dz <= r; ++dz)
    for (int dy = -r; dy <= r; ++dy)
      for (int dx = -r; dx <= r; ++dx)
        if (set.count(pack(k + Eigen::Vector3i(dx, dy, dz)))) return true;
  return false;
}

TEST(RealDataTest, KittiMapAgreesWithOpenCvSgbmPointsOfTheSameFrames) {
  const std::string dir = shared("kitti/odometry_06_0-50/sequences/06");
  if (dir.empty())
    GTEST_SKIP() << "the shared KITTI excerpt is absent (" << GRIDWALK_SHARED_DIR << ")";
  const stereo::StereoDataset d = stereo::open_dataset(dir);
  const map::DatasetDefaults def = map::dataset_defaults(d);
  EXPECT_EQ(def.resolution_m, 0.05);
  EXPECT_NEAR(def.band_far_m, 9.74, 0.01);  // sqrt(0.05 x 707.09 x 0.537 / 0.2)
  map::MapBuilderOptions bo;
  bo.resolution_m = def.resolution_m;
  bo.map.band_near_m = def.band_near_m;
  bo.map.band_far_m = def.band_far_m;
  map::MapBuilder builder(bo);
  map::DatasetMapOptions run;
  run.stereo.depth_near_m = def.depth_near_m;
  run.stereo.depth_far_m = def.depth_far_m;
  const map::DatasetMapResult r = map::map_dataset(d, &builder, run);
  ASSERT_EQ(r.mapped, 51u);
  const auto& m = dynamic_cast<const map::SparseGridMap&>(builder.map());
  const double res = m.resolution();

  // The independent source: SGBM (OpenCV's defaults for a 5 px block) on every frame, the points
  // in the band, in the world by the same poses.
  const stereo::StereoGeometry g = stereo::Rectifier(d.calibration).geometry();
  const int d_min = static_cast<int>(std::floor(g.disparity_of(def.depth_far_m)));
  const int n_disp =
      (static_cast<int>(std::ceil(g.disparity_of(def.depth_near_m))) - d_min + 16) / 16 * 16;
  cv::Ptr<cv::StereoSGBM> sgbm =
      cv::StereoSGBM::create(d_min, n_disp, 5, 8 * 25, 32 * 25, 1, 0, 10, 100, 2);
  std::unordered_map<std::uint64_t, int> sgbm_points;
  for (std::size_t i = 0; i < d.size(); ++i) {
    const cv::Mat1b left = stereo::read_grey_image(d.left_path(i));
    const cv::Mat1b right = stereo::read_grey_image(d.right_path(i));
    cv::Mat disparity16;
    sgbm->compute(left, right, disparity16);
    const Eigen::Isometry3d& X = d.frames[i].X_WL;
    for (int v = 0; v < disparity16.rows; ++v) {
      for (int u = 0; u < disparity16.cols; ++u) {
        const short raw = disparity16.at<short>(v, u);
        if (raw <= (d_min - 1) * 16) continue;  // invalid
        const double z = g.depth_of(raw / 16.0);
        if (!(z >= def.band_near_m && z <= def.band_far_m)) continue;
        const Eigen::Vector3d p_C((u - g.left.cx_px) * z / g.left.fx_px,
                                  (v - g.left.cy_px) * z / g.left.fx_px, z);
        ++sgbm_points[pack(m.lattice_key_of(X * p_C))];
      }
    }
  }
  std::unordered_set<std::uint64_t> sgbm_cells, occupied;
  for (const auto& [k, n] : sgbm_points)
    if (n >= 3) sgbm_cells.insert(k);  // a surface, not a stray match
  std::vector<Eigen::Vector3i> occupied_keys;
  m.for_each_occupied([&](const Eigen::Vector3d& c) {
    occupied_keys.push_back(m.lattice_key_of(c));
    occupied.insert(pack(occupied_keys.back()));
  });
  std::int64_t correct = 0;
  for (const Eigen::Vector3i& k : occupied_keys) correct += near_any(sgbm_cells, k, 2);
  std::int64_t found = 0;
  for (const auto& [k, n] : sgbm_points) {
    if (n < 3) continue;
    const Eigen::Vector3i key(static_cast<int>(k & 0x1FFFFF) - (1 << 20),
                              static_cast<int>((k >> 21) & 0x1FFFFF) - (1 << 20),
                              static_cast<int>((k >> 42) & 0x1FFFFF) - (1 << 20));
    found += near_any(occupied, key, 2);
  }
  const double precision = static_cast<double>(correct) / static_cast<double>(occupied_keys.size());
  const double recall = static_cast<double>(found) / static_cast<double>(sgbm_cells.size());
  const map::MapStats s = m.stats();
  std::printf(
      "KITTI 06 0-50 at %.2f m, band %.2f-%.2f m: %lld occupied cells, %lld blocks (%.0f MB); "
      "SGBM surface cells %zu; precision %.3f, recall %.3f (2 cells)\n",
      res, def.band_near_m, def.band_far_m, static_cast<long long>(s.occupied),
      static_cast<long long>(m.block_count()), m.memory_bytes() / 1e6, sgbm_cells.size(), precision,
      recall);
  // Measured: 92,516 occupied cells, precision 0.982, recall 0.503 (SGBM's smoothness fills the
  // low-texture road that the paper's filters leave out).
  EXPECT_GT(s.occupied, 50000);
  EXPECT_GE(precision, 0.95);
  EXPECT_GE(recall, 0.45);
  // The floor of the world is the road under the first camera: the lowest occupied cells (the
  // road surface; above it kerbs and cars) within 20 m of it lie at z = 0 (farther, the street
  // climbs).
  std::vector<double> road;
  for (const Eigen::Vector3i& k : occupied_keys) {
    const Eigen::Vector3d c = (k.cast<double>().array() + 0.5) * res;
    if (std::abs(c.y()) < 2.0 && c.z() < 0.5 && c.x() < 20) road.push_back(c.z());
  }
  ASSERT_GT(road.size(), 1000u);
  std::nth_element(road.begin(), road.begin() + static_cast<long>(road.size() / 10), road.end());
  std::printf("road within 20 m: 10th percentile of the occupied cells' height %.3f m\n",
              road[road.size() / 10]);
  EXPECT_NEAR(road[road.size() / 10], 0.0, 0.1);
}

}  // namespace
}  // namespace gridwalk
