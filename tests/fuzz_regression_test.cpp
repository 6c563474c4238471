// Every input the fuzzers found crashing a reader (fuzz/regressions/<target>/) now gets a named
// error from it, in the normal build: the readers of the fuzz targets, on each saved file.
#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <map>

#include "gridwalk/core/atomic_file.hpp"
#include "gridwalk/core/error.hpp"
#include "gridwalk/core/pose_file.hpp"
#include "gridwalk/core/tum.hpp"
#include "gridwalk/loco/robot_model.hpp"
#include "gridwalk/loco/walk_plan.hpp"
#include "gridwalk/map/grid_map.hpp"
#include "gridwalk/map/octomap_layer.hpp"
#include "gridwalk/sim/scene.hpp"
#include "gridwalk/stereo/calibration.hpp"
#include "gridwalk/stereo/dataset.hpp"
#include "gridwalk/stereo/image_io.hpp"
#include "gridwalk/stereo/point_cloud.hpp"

namespace gridwalk {
namespace {

namespace fs = std::filesystem;

TEST(FuzzRegressionTest, EveryCrashFoundIsANamedErrorNow) {
  const std::map<std::string, std::function<void(const std::string&)>> readers = {
      {"calibration_yaml", [](const std::string& p) { stereo::load_calibration(p); }},
      {"calibration_txt", [](const std::string& p) { stereo::load_calibration(p); }},
      {"pfm", [](const std::string& p) { stereo::read_pfm(p); }},
      {"pcd", [](const std::string& p) { stereo::read_pcd(p); }},
      {"gwm", [](const std::string& p) { map::load_grid_map(p); }},
      {"bt", [](const std::string& p) { map::OctoMapLayer::load(p); }},
      {"scene", [](const std::string& p) { sim::load_scene(p); }},
      {"steps", [](const std::string& p) { loco::load_walk_plan(p); }},
      {"tum", [](const std::string& p) { read_tum(p); }},
      {"urdf", [](const std::string& p) { loco::RobotModel::load(p); }},
      {"kitti_calib",
       [](const std::string& p) {
         stereo::parse_kitti_calibration(read_file(p), p, cv::Size(1226, 370));
       }},
      {"euroc_sensor", [](const std::string& p) { stereo::parse_euroc_camera(read_file(p), p); }},
      {"euroc_csv",
       [](const std::string& p) {
         const std::string text = read_file(p);
         try {
           stereo::parse_euroc_image_list(text, p);
         } catch (const InputError&) {
         }
         stereo::parse_euroc_groundtruth(text, p);
       }},
      {"pose_file", [](const std::string& p) { read_pose_file(p); }},
  };
  const fs::path root = fs::path(GRIDWALK_SOURCE_DIR) / "fuzz" / "regressions";
  int files = 0;
  for (const auto& dir : fs::directory_iterator(root)) {
    const std::string target = dir.path().filename().string();
    ASSERT_TRUE(readers.count(target)) << "no reader for fuzz/regressions/" << target;
    for (const auto& f : fs::directory_iterator(dir.path())) {
      ++files;
      const std::string path = f.path().string();
      try {
        readers.at(target)(path);
        ADD_FAILURE() << path << " was read without an error";
      } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find(f.path().filename().string()), std::string::npos)
            << "the error does not name the file: " << e.what();
      }
    }
  }
  EXPECT_GE(files, 5);
}

}  // namespace
}  // namespace gridwalk
