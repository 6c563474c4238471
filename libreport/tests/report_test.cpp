// The report's parts: gnuplot figures of the asked size, CSV tables with named errors, the
// map drawn as cells against the renderer's own picture of the scene, snapshots against the
// projected box, and the footsteps against the step plan.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "gridwalk/core/atomic_file.hpp"
#include "gridwalk/core/error.hpp"
#include "gridwalk/loco/pattern_generator.hpp"
#include "gridwalk/loco/robot_model.hpp"
#include "gridwalk/loco/walk_plan.hpp"
#include "gridwalk/map/dense_map.hpp"
#include "gridwalk/report/figures.hpp"
#include "gridwalk/report/gnuplot.hpp"
#include "gridwalk/report/run_files.hpp"
#include "gridwalk/report/table.hpp"
#include "gridwalk/sim/gate_simulation.hpp"
#include "gridwalk/sim/renderer.hpp"
#include "gridwalk/sim/scene.hpp"

namespace gridwalk::report {
namespace {

namespace fs = std::filesystem;

class ReportFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("gridwalk_report_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

using GnuplotTest = ReportFiles;

TEST_F(GnuplotTest, DrawsAPngOfTheAskedSizeAndAnSvg) {
  if (gnuplot_program().empty()) GTEST_SKIP() << "gnuplot is not installed (gnuplot-nox)";
  write_bytes_atomically(path("d.csv"), "x,y\n0,0\n1,1\n2,4\n");
  plot(
      "set datafile separator ','; set datafile columnheaders\nplot 'd.csv' using 'x':'y' with "
      "lines title 'y'\n",
      path("f"), 640, 400, dir_.string());
  const cv::Mat png = cv::imread(path("f.png"), cv::IMREAD_COLOR);
  ASSERT_FALSE(png.empty());
  EXPECT_EQ(png.cols, 640);
  EXPECT_EQ(png.rows, 400);
  // Not blank: axes, text and the curve darken some pixels.
  cv::Mat grey;
  cv::cvtColor(png, grey, cv::COLOR_BGR2GRAY);
  EXPECT_GT(cv::countNonZero(grey < 128), 500);
  const std::string svg = read_file(path("f.svg"));
  EXPECT_NE(svg.find("<svg"), std::string::npos);
  EXPECT_NE(svg.find("width=\"640\""), std::string::npos);
  EXPECT_TRUE(fs::exists(path("f.gp")));  // the script stays beside the figure
  for (const auto& e : fs::directory_iterator(dir_))
    EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << e.path();
}

TEST_F(GnuplotTest, AFailingScriptIsNamedAndLeavesNoFigure) {
  if (gnuplot_program().empty()) GTEST_SKIP() << "gnuplot is not installed (gnuplot-nox)";
  const std::string m = message_of(
      [&] { plot("plot 'missing.csv' using 1:2\n", path("f"), 320, 240, dir_.string()); });
  EXPECT_NE(m.find("gnuplot failed on"), std::string::npos) << m;
  EXPECT_NE(m.find("f.gp"), std::string::npos) << m;
  EXPECT_NE(m.find("missing.csv"), std::string::npos) << m;
  EXPECT_FALSE(fs::exists(path("f.png")));
  EXPECT_FALSE(fs::exists(path("f.svg")));
  EXPECT_FALSE(fs::exists(path("f.png.tmp")));
}

TEST_F(GnuplotTest, WithoutGnuplotTheErrorSaysHowToInstallIt) {
  ::setenv("GRIDWALK_GNUPLOT", "/nonexistent/gnuplot", 1);
  const std::string m = message_of([&] { plot("plot x\n", path("f"), 320, 240, dir_.string()); });
  ::unsetenv("GRIDWALK_GNUPLOT");
  EXPECT_NE(m.find("apt-get install gnuplot-nox"), std::string::npos) << m;
  EXPECT_NE(m.find("f"), std::string::npos) << m;
  EXPECT_NE(
      message_of([&] { plot("plot x\n", path("g"), 10, 240, dir_.string()); }).find("10 x 240"),
      std::string::npos);
}

using TableTest = ReportFiles;

TEST_F(TableTest, ReadsColumnsByNameAndNamesWhatIsWrong) {
  write_bytes_atomically(path("t.csv"), "a,b\n1,2.5\n-3,4e-3\n");
  const Table t = Table::read(path("t.csv"));
  ASSERT_EQ(t.rows(), 2u);
  EXPECT_DOUBLE_EQ(t.column("a")[1], -3);
  EXPECT_DOUBLE_EQ(t.column("b")[1], 4e-3);
  EXPECT_NE(message_of([&] { (void)t.column("c"); }).find("no column c"), std::string::npos);
  write_bytes_atomically(path("bad.csv"), "a,b\n1,2\n3,x\n");
  EXPECT_NE(message_of([&] { Table::read(path("bad.csv")); }).find("bad.csv:3: b = 'x'"),
            std::string::npos);
  write_bytes_atomically(path("short.csv"), "a,b\n1\n");
  EXPECT_NE(message_of([&] { Table::read(path("short.csv")); }).find("short.csv:2: 1 fields"),
            std::string::npos);
  write_bytes_atomically(path("empty.csv"), "");
  EXPECT_NE(message_of([&] { Table::read(path("empty.csv")); }).find("empty"), std::string::npos);
  EXPECT_NE(message_of([&] { Table::read(path("none.csv")); }).find("none.csv: cannot open"),
            std::string::npos);
}

// The map of one box, drawn from the camera that saw it, covers the pixels where the renderer
// saw the box: two independent pictures of the same cells (ray marching through the grid
// against ray casting the scene's box).
TEST(MapViewTest, OccupiedCellsCoverThePixelsWhereTheBoxWasSeen) {
  sim::Scene scene;
  scene.floor = false;
  scene.boxes.push_back(sim::Box{Eigen::Vector3d(3.0, -0.3, 0.0), Eigen::Vector3d(3.4, 0.3, 1.0)});
  sim::CameraModel cam;
  cam.width_px = 320;
  cam.height_px = 240;
  const sim::Renderer renderer(scene, cam);
  const Eigen::Isometry3d X_WC = sim::camera_pose(Eigen::Vector3d(0, 0, 0.5), 0, 0);
  cv::Mat1b image;
  cv::Mat1f depth;
  renderer.render_view(X_WC, &image, &depth);
  map::MapOptions mo;
  mo.band_near_m = 0.5;
  mo.band_far_m = 10;
  map::DenseGridMap m(map::GridSpec::from_bounds(Eigen::Vector3d(2.0, -1.0, 0.0),
                                                 Eigen::Vector3d(4.5, 1.0, 1.5), 0.02),
                      mo);
  map::DepthFrame f;
  f.depth_m = depth;
  f.camera = cam.pinhole();
  f.X_WC = X_WC;
  m.integrate(f);
  MapViewOptions o;
  o.hidden = false;
  const cv::Mat3b view = render_map_view(m, X_WC, cam, o);
  long both = 0, seen = 0, drawn = 0;
  for (int y = 0; y < cam.height_px; ++y)
    for (int x = 0; x < cam.width_px; ++x) {
      const cv::Vec3b p = view(y, x);
      const bool red = p[2] > 120 && p[1] < 90 && p[0] < 90;
      const bool box = std::isfinite(depth(y, x));
      both += red && box;
      seen += box;
      drawn += red;
    }
  ASSERT_GT(seen, 10000);
  const double iou = static_cast<double>(both) / static_cast<double>(seen + drawn - both);
  std::cout << "box pixels " << seen << ", red pixels " << drawn << ", IoU " << iou << "\n";
  EXPECT_GT(iou, 0.9);
}

// A box in a snapshot covers the convex hull of its projected corners.
TEST(SnapshotTest, ABoxCoversItsProjectedOutline) {
  sim::Scene scene;
  scene.floor = false;
  sim::CameraModel cam;
  cam.width_px = 320;
  cam.height_px = 240;
  cam.vfov_deg = 45;
  const sim::Renderer renderer(scene, cam);
  sim::OrientedBox b;
  b.X_WB.translation() = Eigen::Vector3d(3.0, 0.2, 0.6);
  b.X_WB.linear() = (Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()) *
                     Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()))
                        .toRotationMatrix();
  b.half_size = Eigen::Vector3d(0.2, 0.1, 0.3);
  const Eigen::Isometry3d X_WC = sim::camera_pose(Eigen::Vector3d(0, 0, 0.5), 0, 0);
  const cv::Mat3b img = renderer.render_snapshot(X_WC, {b});
  long covered = 0;
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) covered += img(y, x) != cv::Vec3b(235, 225, 215);
  std::vector<cv::Point2f> corners;
  const Eigen::Isometry3d X_CW = X_WC.inverse();
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector3d p =
        X_CW * (b.X_WB * Eigen::Vector3d((c & 1 ? 1 : -1) * 0.2, (c & 2 ? 1 : -1) * 0.1,
                                         (c & 4 ? 1 : -1) * 0.3));
    // Pixel centres at integer coordinates: the pixel (u, v) covers u - 0.5 to u + 0.5.
    corners.emplace_back(
        static_cast<float>(cam.pinhole().cx_px + cam.pinhole().fx_px * p.x() / p.z() + 0.5),
        static_cast<float>(cam.pinhole().cy_px + cam.pinhole().fx_px * p.y() / p.z() + 0.5));
  }
  std::vector<cv::Point2f> hull;
  cv::convexHull(corners, hull);
  const double area = cv::contourArea(hull), perimeter = cv::arcLength(hull, true);
  ASSERT_GT(area, 1000);
  std::cout << "covered " << covered << " px, outline " << area << " px, perimeter " << perimeter
            << " px\n";
  EXPECT_NEAR(static_cast<double>(covered), area, 0.5 * perimeter);
}

using PatternFilesTest = ReportFiles;

// footsteps.csv lists the start soles and then every step of the plan, where the plan put it.
TEST_F(PatternFilesTest, FootstepsAreThePlansSteps) {
  loco::RobotModel model = loco::RobotModel::load(loco::default_robot_path());
  loco::PatternGenerator generator(model);
  const loco::WalkPlan plan =
      loco::load_walk_plan(std::string(GRIDWALK_SOURCE_DIR) + "/datasets/walks/flat_walk.yaml");
  const loco::Pattern pattern = generator.generate(plan);
  write_pattern_files(dir_.string(), pattern, generator.sole(), 4);
  const Table feet = Table::read(path("footsteps.csv"));
  ASSERT_EQ(feet.rows(), plan.steps.size() + 2);
  for (std::size_t s = 0; s < plan.steps.size(); ++s) {
    const loco::StepSpec& step = plan.steps[s];
    EXPECT_EQ(feet.column("left")[s + 2], step.foot == loco::Foot::kLeft ? 1.0 : 0.0) << s;
    EXPECT_NEAR(feet.column("x_m")[s + 2], step.to.x(), 1e-6) << s;
    EXPECT_NEAR(feet.column("y_m")[s + 2], step.to.y(), 1e-6) << s;
    EXPECT_NEAR(feet.column("yaw_rad")[s + 2], step.to.z(), 1e-6) << s;
  }
  EXPECT_NEAR(feet.column("sole_x_max_m")[0] - feet.column("sole_x_min_m")[0],
              generator.sole().x_max - generator.sole().x_min, 1e-6);
  const Table p = Table::read(path("pattern.csv"));
  const std::size_t n = pattern.samples.size();
  EXPECT_EQ(p.rows(), (n - 1) / 4 + 1 + ((n - 1) % 4 ? 1 : 0));
  EXPECT_NEAR(p.column("t_s").back(), pattern.samples.back().t, 1e-6);
  EXPECT_NEAR(p.column("zmp_ref_x_m")[10], pattern.samples[40].zmp_ref.x(), 1e-6);
}

}  // namespace
}  // namespace gridwalk::report

namespace gridwalk::report {
namespace {

namespace fs = std::filesystem;

std::string file_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// A program that runs GateSimulation from code and writes its folder with write_gate_run gets
// the folder gridwalk simulate writes: the same files, byte for byte, and the same summary but
// for the wall times (and the scene's label). A board whose opening no posture passes: the robot
// stops in front of it (about 17 s simulated).
TEST(RunFolderTest, TheFolderWrittenFromCodeIsTheCommandLines) {
  const fs::path dir = fs::path(GRIDWALK_TESTING_DIR) / "run_folder_test";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string scene_file = (dir / "small.yaml").string();
  write_bytes_atomically(
      scene_file,
      "gates:\n  - {x: 4.0, thickness: 0.05, board_width: 2.0, board_height: 2.0, "
      "opening_width: 0.4, opening_height: 0.9, opening_center_y: 0.0, opening_bottom: 0.0}\n"
      "boxes:\n  - {min: [8.0, -3.0, 0.0], max: [8.2, 3.0, 3.0]}\n");
  const fs::path cli = dir / "cli", code = dir / "code";
  const std::string command = std::string(GRIDWALK_EXE) + " simulate --scene " + scene_file +
                              " --map-end 5.5 --max-time 40 --no-report --out " + cli.string() +
                              " > " + (dir / "cli.json").string() + " 2> " +
                              (dir / "cli.err").string();
  ASSERT_EQ(std::system(command.c_str()), 0) << file_bytes(dir / "cli.err");

  const sim::Scene scene = sim::load_scene(scene_file);
  sim::GateSimOptions o;
  o.map_max.x() = 5.5;
  o.max_time_s = 40;
  sim::GateSimulation simulation(scene, o);
  const sim::GateSimResult r = simulation.run();
  const nlohmann::json summary = write_gate_run(code.string(), simulation, scene, o, r, scene_file);
  EXPECT_TRUE(r.stopped) << r.stop_reason;

  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(cli)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  std::vector<std::string> from_code;
  for (const auto& e : fs::directory_iterator(code))
    from_code.push_back(e.path().filename().string());
  std::sort(from_code.begin(), from_code.end());
  EXPECT_EQ(names, from_code);
  EXPECT_EQ(names.size(), 15u);
  for (const std::string& n : names) {
    if (n == run_file::kSummary) continue;
    EXPECT_EQ(file_bytes(cli / n), file_bytes(code / n)) << n;
  }
  nlohmann::json a = nlohmann::json::parse(file_bytes(cli / run_file::kSummary));
  nlohmann::json b = nlohmann::json::parse(file_bytes(code / run_file::kSummary));
  EXPECT_EQ(b, summary);
  for (nlohmann::json* j : {&a, &b})
    for (const char* k :
         {"wall_time_s", "real_time_factor", "stage_wall_s", "stage_share", "stage_overlap_s"})
      j->erase(k);
  EXPECT_EQ(a, b);
  EXPECT_GT(a["steps"].size(), 5u);
  EXPECT_EQ(a["steps"].size(), r.steps.size());
  // The files read back by their columns' names (the figures' way).
  const Table steps = Table::read((code / run_file::kFig13Steps).string());
  ASSERT_EQ(steps.rows(), r.steps.size());
  EXPECT_NEAR(steps.column("x_m").back(), r.steps.back().x, 1e-5);
  const Table pattern = Table::read((code / run_file::kPattern).string());
  EXPECT_NEAR(pattern.column("t_s").back(), r.pattern.samples.back().t, 1e-6);
}

}  // namespace
}  // namespace gridwalk::report
