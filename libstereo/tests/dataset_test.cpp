// The dataset readers on the real KITTI and EuRoC excerpts, and on broken copies of them.
#include "gridwalk/stereo/dataset.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "gridwalk/core/atomic_file.hpp"
#include "gridwalk/core/error.hpp"
#include "gridwalk/core/pose_file.hpp"
#include "gridwalk/stereo/ground_plane.hpp"
#include "gridwalk/stereo/image_io.hpp"
#include "test_util.hpp"

namespace gridwalk::stereo {
namespace {

namespace fs = std::filesystem;

constexpr const char* kKitti = "kitti/odometry_06_0-50/sequences/06";
constexpr const char* kEuroc = "euroc/V1_01_easy_frames21-60";

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// A fresh copy of a shared folder in the temporary directory (the shared data is read-only).
fs::path copy_of(const std::string& from, const std::string& name) {
  const fs::path to = fs::temp_directory_path() / ("gridwalk_dataset_test_" + name);
  fs::remove_all(to);
  fs::copy(from, to, fs::copy_options::recursive);
  return to;
}

TEST(KittiDatasetTest, ReadsTheOfficialLayoutWithItsPosesAndCalibration) {
  GRIDWALK_REQUIRE_SHARED(dir, kKitti);
  const StereoDataset d = open_dataset(dir);
  EXPECT_EQ(d.format, DatasetFormat::kKitti);
  ASSERT_EQ(d.size(), 51u);
  EXPECT_EQ(d.frames_with_pose, 51u);
  EXPECT_NE(d.poses_source.find("poses/06.txt"), std::string::npos) << d.poses_source;
  EXPECT_TRUE(d.calibration.rectified);
  EXPECT_EQ(d.calibration.image_size, cv::Size(1226, 370));
  EXPECT_DOUBLE_EQ(d.calibration.K_left(0, 0), 707.0912);
  EXPECT_DOUBLE_EQ(d.calibration.K_left(0, 2), 601.8873);
  EXPECT_NEAR(-d.calibration.T[0], 379.8145 / 707.0912, 1e-12);  // 0.537 m
  EXPECT_NEAR(d.frames[10].stamp_s, 1.0, 1e-12);                 // no times.txt: 10 Hz
  EXPECT_NE(d.frames[7].right_path.find("image_1/000007.png"), std::string::npos);
  // The world: the floor plane under the first camera, which is about 1.65 m above it (KITTI's
  // mounting height) and nearly level.
  const Eigen::Isometry3d& W0 = d.world_from_first_camera;
  EXPECT_NEAR(W0.translation().z(), 1.65, 0.1) << d.world_frame;
  EXPECT_NEAR(W0.translation().head<2>().norm(), 0.0, 1e-12);
  const Eigen::Vector3d forward = W0.linear().col(2);  // the optical axis in the world
  EXPECT_GT(forward.x(), std::cos(3 * M_PI / 180));
  EXPECT_NEAR(forward.y(), 0.0, 1e-12);
  EXPECT_LT(std::abs(forward.z()), std::sin(3 * M_PI / 180));
  // Frame 50's camera, from the ground-truth row 50: 1.2 m a frame forward, in world x.
  const PoseFile gt = read_pose_file(dir + "/../../poses/06.txt");
  const Eigen::Isometry3d expected = W0 * gt.poses[50].X_WS;
  EXPECT_LT((d.frames[50].X_WL.matrix() - expected.matrix()).norm(), 1e-9);
  EXPECT_GT(d.frames[50].X_WL.translation().x(), 55.0);
  // Without the fit: level, at the height given.
  DatasetOptions level;
  level.fit_ground = false;
  level.kitti_camera_height_m = 1.7;
  const StereoDataset l = open_dataset(dir, level);
  EXPECT_NEAR(l.world_from_first_camera.translation().z(), 1.7, 1e-12);
  EXPECT_LT((l.world_from_first_camera.linear() - R_world_camera_forward()).norm(), 1e-9);
}

TEST(KittiDatasetTest, BrokenCopiesAreNamed) {
  GRIDWALK_REQUIRE_SHARED(dir, kKitti);
  const fs::path root = copy_of(dir + "/../..", "kitti");
  const fs::path seq = root / "sequences" / "06";
  const std::string calib = read_file((seq / "calib.txt").string());
  // No calib.txt.
  fs::remove(seq / "calib.txt");
  EXPECT_NE(error_of([&] { open_dataset(seq.string()); }).find("has no calib.txt"),
            std::string::npos);
  // A P1 row with no baseline.
  std::string no_baseline = calib;
  no_baseline.replace(no_baseline.find("-3.798145000000e+02"), 19, "0.000000000000e+00");
  write_bytes_atomically((seq / "calib.txt").string(), no_baseline);
  const std::string e1 = error_of([&] { open_dataset(seq.string()); });
  EXPECT_NE(e1.find("calib.txt: P1 gives baseline"), std::string::npos) << e1;
  // A P0 value that is not a number, and no P1 at all.
  std::string nan = calib;
  nan.replace(nan.find("7.070912000000e+02"), 18, "seven");
  write_bytes_atomically((seq / "calib.txt").string(), nan);
  EXPECT_NE(error_of([&] { open_dataset(seq.string()); }).find("P0 value 1 = seven"),
            std::string::npos);
  write_bytes_atomically((seq / "calib.txt").string(), calib.substr(0, calib.find("P1:")));
  EXPECT_NE(error_of([&] { open_dataset(seq.string()); }).find("no P1 row"), std::string::npos);
  write_bytes_atomically((seq / "calib.txt").string(), calib);
  // A poses file with fewer rows than frames.
  const std::string poses = read_file((root / "poses" / "06.txt").string());
  write_bytes_atomically((root / "poses" / "short.txt").string(),
                         poses.substr(0, poses.find('\n', 5000) + 1));  // 32 rows
  DatasetOptions o;
  o.poses_path = (root / "poses" / "short.txt").string();
  const std::string e2 = error_of([&] { open_dataset(seq.string(), o); });
  EXPECT_NE(e2.find("short.txt has "), std::string::npos) << e2;
  EXPECT_NE(e2.find("has 32 poses for 51 frames"), std::string::npos) << e2;
  // No poses at all: named, unless poses are not needed.
  fs::rename(root / "poses" / "06.txt", root / "poses" / "hidden.txt");
  const std::string e3 = error_of([&] { open_dataset(seq.string()); });
  EXPECT_NE(e3.find("has no poses: give --poses"), std::string::npos) << e3;
  DatasetOptions none;
  none.require_poses = false;
  const StereoDataset d = open_dataset(seq.string(), none);
  EXPECT_EQ(d.frames_with_pose, 0u);
  EXPECT_EQ(d.size(), 51u);
  // TUM lines of the same poses work as KITTI rows do.
  const PoseFile rows = read_pose_file((root / "poses" / "hidden.txt").string());
  write_tum((root / "poses" / "06.tum").string(), rows.poses);
  o.poses_path = (root / "poses" / "06.tum").string();
  const StereoDataset t = open_dataset(seq.string(), o);
  EXPECT_EQ(t.frames_with_pose, 51u);
  fs::remove_all(root);
}

// Rectified with the dataset's own calibration, corners tracked from the left image into the
// right one lie on the same row; the raw pair's do not.
double median_row_offset(const cv::Mat& left, const cv::Mat& right, int* tracked) {
  std::vector<cv::Point2f> corners, found;
  cv::goodFeaturesToTrack(left, corners, 600, 0.01, 8);
  std::vector<unsigned char> ok;
  std::vector<float> err;
  cv::calcOpticalFlowPyrLK(left, right, corners, found, ok, err, cv::Size(21, 21), 3);
  std::vector<double> dy;
  for (std::size_t i = 0; i < corners.size(); ++i) {
    const double dx = corners[i].x - found[i].x;  // disparity
    if (ok[i] && err[i] < 30 && dx > 1 && dx < 100)
      dy.push_back(std::abs(found[i].y - corners[i].y));
  }
  *tracked = static_cast<int>(dy.size());
  if (dy.empty()) return 1e9;
  std::nth_element(dy.begin(), dy.begin() + static_cast<long>(dy.size() / 2), dy.end());
  return dy[dy.size() / 2];
}

TEST(EurocDatasetTest, RectifiedRowsMatchAndTheFloorIsWhereTheGroundTruthPutsIt) {
  GRIDWALK_REQUIRE_SHARED(dir, kEuroc);
  DatasetOptions o;
  o.poses_path = dir + "/groundtruth_body_tum.txt";
  const StereoDataset d = open_dataset(dir, o);
  EXPECT_EQ(d.format, DatasetFormat::kEuroc);
  ASSERT_EQ(d.size(), 40u);
  EXPECT_EQ(d.frames_with_pose, 40u);
  EXPECT_LT(d.pose_gap_max_s, 0.003);  // 200 Hz ground truth
  EXPECT_FALSE(d.calibration.rectified);
  EXPECT_EQ(d.calibration.image_size, cv::Size(752, 480));
  ASSERT_EQ(d.calibration.D_left.size(), 4u);
  EXPECT_DOUBLE_EQ(d.calibration.D_left[0], -0.28340811);
  EXPECT_NEAR(cv::norm(d.calibration.T), 0.110, 0.002);  // the VI-sensor's 11 cm baseline
  const Rectifier rect(d.calibration);
  const std::vector<std::size_t> frames = {0, 20, 39};
  for (const std::size_t i : frames) {
    const cv::Mat1b left = read_grey_image(d.left_path(i)),
                    right = read_grey_image(d.right_path(i));
    cv::Mat l, r;
    ASSERT_TRUE(rect.rectify(left, right, &l, &r));
    int n_rect = 0, n_raw = 0;
    const double dy_rect = median_row_offset(l, r, &n_rect);
    const double dy_raw = median_row_offset(left, right, &n_raw);
    std::printf("EuRoC frame %zu: median |dy| %.3f px rectified (%d corners), %.3f px raw (%d)\n",
                i, dy_rect, n_rect, dy_raw, n_raw);
    EXPECT_GT(n_rect, 40);
    EXPECT_LT(dy_rect, 0.5);
    EXPECT_GT(dy_raw, 2 * dy_rect);
    // The floor from stereo (in the rectified camera's frame) against the ground truth: the
    // Vicon frame's floor is z = 0, so the camera's height is its z.
    GroundPlaneOptions g;
    g.depth_near_m = 0.5;
    g.depth_far_m = 5.0;
    GroundPlane gp;
    ASSERT_TRUE(fit_ground_plane(d.calibration, left, right, g, &gp));
    Eigen::Matrix3d R_rect_raw;
    for (int k = 0; k < 9; ++k) R_rect_raw(k / 3, k % 3) = rect.rotation().val[k];
    const Eigen::Matrix3d R_W_rect = d.frames[i].X_WL.linear() * R_rect_raw.transpose();
    const Eigen::Vector3d up = R_W_rect * gp.normal_C;
    const double camera_z = d.frames[i].X_WL.translation().z();
    std::printf(
        "  floor: %d points, camera %.3f m above it (ground truth z %.3f m), normal %.2f "
        "deg off vertical\n",
        gp.inliers, gp.height_m, camera_z, std::acos(std::min(1.0, up.z())) * 180 / M_PI);
    EXPECT_NEAR(gp.height_m, camera_z, 0.03);
    EXPECT_LT(std::acos(std::min(1.0, up.z())) * 180 / M_PI, 3.0);
  }
}

TEST(EurocDatasetTest, BrokenCopiesAreNamed) {
  GRIDWALK_REQUIRE_SHARED(dir, kEuroc);
  const fs::path root = copy_of(dir, "euroc");
  const fs::path cam0 = root / "mav0" / "cam0";
  const std::string sensor = read_file((cam0 / "sensor.yaml").string());
  // Without --poses and without the ground-truth folder: named.
  const std::string e0 = error_of([&] { open_dataset(root.string()); });
  EXPECT_NE(e0.find("has no poses: give --poses"), std::string::npos) << e0;
  DatasetOptions o;
  o.poses_path = (root / "groundtruth_body_tum.txt").string();
  // Distortion coefficients that are not numbers.
  std::string bad = sensor;
  bad.replace(bad.find("-0.28340811"), 11, "minus_0.28");
  write_bytes_atomically((cam0 / "sensor.yaml").string(), bad);
  const std::string e1 = error_of([&] { open_dataset(root.string(), o); });
  EXPECT_NE(e1.find("cam0/sensor.yaml"), std::string::npos) << e1;
  EXPECT_NE(e1.find("distortion_coefficients[0] = minus_0.28"), std::string::npos) << e1;
  // Another distortion model.
  bad = sensor;
  bad.replace(bad.find("radial-tangential"), 17, "equidistant");
  write_bytes_atomically((cam0 / "sensor.yaml").string(), bad);
  EXPECT_NE(
      error_of([&] { open_dataset(root.string(), o); }).find("distortion_model = equidistant"),
      std::string::npos);
  // No sensor.yaml.
  fs::remove(cam0 / "sensor.yaml");
  const std::string e2 = error_of([&] { open_dataset(root.string(), o); });
  EXPECT_NE(e2.find("cam0/sensor.yaml"), std::string::npos) << e2;
  write_bytes_atomically((cam0 / "sensor.yaml").string(), sensor);
  // KITTI rows are not EuRoC poses (they have no times).
  write_bytes_atomically((root / "rows.txt").string(),
                         "1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 0 0 1 0 0 0 0 1 0\n");
  DatasetOptions rows = o;
  rows.poses_path = (root / "rows.txt").string();
  EXPECT_NE(error_of([&] { open_dataset(root.string(), rows); }).find("not KITTI rows"),
            std::string::npos);
  // Poses far from the images' times: the frames have none, each says why.
  write_bytes_atomically((root / "late.txt").string(), "1403715300 0 0 1 0 0 0 1\n");
  DatasetOptions late = o;
  late.poses_path = (root / "late.txt").string();
  late.require_poses = false;
  const StereoDataset d = open_dataset(root.string(), late);
  EXPECT_EQ(d.frames_with_pose, 0u);
  EXPECT_NE(d.frames[0].pose_note.find("s away (max 0.02 s)"), std::string::npos)
      << d.frames[0].pose_note;
  // A right image missing from cam1's list: that frame alone is unusable.
  const std::string list = read_file((root / "mav0/cam1/data.csv").string());
  const auto second = list.find('\n', list.find('\n') + 1);
  write_bytes_atomically((root / "mav0/cam1/data.csv").string(),
                         list.substr(0, list.find('\n') + 1) + list.substr(second + 1));
  const StereoDataset m = open_dataset(root.string(), o);
  EXPECT_NE(m.frames[0].problem.find("no cam1 image with stamp"), std::string::npos);
  EXPECT_TRUE(m.frames[1].problem.empty());
  fs::remove_all(root);
}

TEST(DatasetTest, LayoutsAreDetectedAndUnknownFoldersNamed) {
  const fs::path root = fs::temp_directory_path() / "gridwalk_dataset_detect";
  fs::remove_all(root);
  fs::create_directories(root / "empty");
  EXPECT_NE(error_of([&] {
              detect_dataset_format((root / "empty").string());
            }).find("not a stereo dataset"),
            std::string::npos);
  EXPECT_NE(error_of([&] {
              detect_dataset_format((root / "nowhere").string());
            }).find("dataset folder not found"),
            std::string::npos);
  fs::create_directories(root / "seqs" / "a" / "image_0");
  write_bytes_atomically((root / "seqs/a/calib.txt").string(), "P0: 1\n");
  fs::create_directories(root / "seqs" / "b" / "mav0" / "cam0");
  fs::create_directories(root / "seqs" / "b" / "mav0" / "cam1");
  fs::create_directories(root / "seqs" / "c");
  const std::vector<std::string> found = find_datasets((root / "seqs").string());
  ASSERT_EQ(found.size(), 2u);
  EXPECT_EQ(detect_dataset_format(found[0]), DatasetFormat::kKitti);
  EXPECT_EQ(detect_dataset_format(found[1]), DatasetFormat::kEuroc);
  EXPECT_TRUE(find_datasets((root / "seqs" / "c").string()).empty());
  fs::remove_all(root);
}

}  // namespace
}  // namespace gridwalk::stereo
