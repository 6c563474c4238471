// The gridwalk program as a user runs it: exit codes, one-line errors that name the file or
// option, no output on failure, and the JSON contracts other tools read.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>

#include "gridwalk/core/atomic_file.hpp"
#include "gridwalk/core/pose_file.hpp"
#include "gridwalk/core/tum.hpp"
#include "gridwalk/map/dense_map.hpp"
#include "gridwalk/stereo/image_io.hpp"
#include "gridwalk/stereo/point_cloud.hpp"
#include "gridwalk/stereo/synthetic.hpp"

namespace gridwalk {
namespace {

double seconds_now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

namespace fs = std::filesystem;

struct Outcome {
  int code = -1;
  std::string out, err;
};

std::string quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

class CliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("gridwalk_cli_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    // A small textured pair with known disparity 10 px.
    stereo::SyntheticOptions so;
    so.size = cv::Size(160, 120);
    so.noise_sigma = 0.5;
    const stereo::SyntheticPair p =
        stereo::render_synthetic_pair({stereo::slanted_plane(10.0, 0, 0, 3)}, so);
    stereo::write_image(path("l.png"), p.left);
    stereo::write_image(path("r.png"), p.right);
    cv::Mat1b wide(120, 150, std::uint8_t{0});
    stereo::write_image(path("narrow.png"), wide);
    stereo::write_image(path("tiny.png"), p.left(cv::Rect(0, 0, 40, 30)));
    write_bytes_atomically(path("fake.png"), "not an image at all");
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  Outcome run(const std::vector<std::string>& args) const {
    std::string cmd = quote(GRIDWALK_EXE);
    for (const std::string& a : args) cmd += " " + quote(a);
    cmd += " >" + quote(path("stdout.txt")) + " 2>" + quote(path("stderr.txt"));
    Outcome r;
    const int status = std::system(cmd.c_str());
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.out = read_file(path("stdout.txt"));
    r.err = read_file(path("stderr.txt"));
    fs::remove(path("stdout.txt"));
    fs::remove(path("stderr.txt"));
    return r;
  }

  // Bad input: exit code 2, exactly one line on stderr containing every `needle`, nothing on
  // stdout, and no output file.
  void expect_bad_input(const std::vector<std::string>& args,
                        const std::vector<std::string>& needles) {
    const Outcome r = run(args);
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    for (const std::string& n : needles)
      EXPECT_NE(r.err.find(n), std::string::npos) << "missing '" << n << "' in: " << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
    for (const char* out : {"out.pfm", "out.pcd", "out.png"})
      EXPECT_FALSE(fs::exists(path(out))) << out << " was written";
    std::vector<std::string> leftovers;
    for (const auto& e : fs::directory_iterator(dir_)) {
      const std::string name = e.path().filename().string();
      if (name.find(".tmp") != std::string::npos) leftovers.push_back(name);
    }
    EXPECT_TRUE(leftovers.empty()) << leftovers.front();
  }

  std::vector<std::string> stereo_args(const std::string& left, const std::string& right) const {
    return {"stereo",
            "--left",
            left,
            "--right",
            right,
            "--num-disparities",
            "16",
            "--disparity-out",
            path("out.pfm"),
            "--png-out",
            path("out.png")};
  }

  fs::path dir_;
};

TEST_F(CliTest, StereoWritesTheDisparityAndReportsEveryFilter) {
  const Outcome r = run(stereo_args(path("l.png"), path("r.png")));
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  const cv::Mat1f d = stereo::read_pfm(path("out.pfm"));
  ASSERT_EQ(d.size(), cv::Size(160, 120));
  long valid = 0;
  double err = 0;
  for (int y = 0; y < d.rows; ++y) {
    for (int x = 0; x < d.cols; ++x) {
      if (!std::isfinite(d(y, x))) continue;
      ++valid;
      err = std::max(err, std::abs(d(y, x) - 10.0));
    }
  }
  EXPECT_EQ(j["pixels"]["valid"].get<long>(), valid);
  EXPECT_LT(err, 0.5);
  for (const char* f : {"texture", "limit", "min_sad", "sharpness", "competitive", "spike"}) {
    EXPECT_TRUE(j["pixels"]["removed"].contains(f)) << f;
  }
  EXPECT_TRUE(fs::exists(path("out.png")));
}

TEST_F(CliTest, BadInputsGetOneLineExitTwoAndNoOutput) {
  expect_bad_input(stereo_args(path("missing.png"), path("r.png")), {"missing.png"});
  expect_bad_input(stereo_args(path("fake.png"), path("r.png")), {"fake.png", "not an image"});
  expect_bad_input(stereo_args(path("l.png"), path("narrow.png")), {"160x120", "150x120"});
  auto args = stereo_args(path("l.png"), path("r.png"));
  args.insert(args.end(), {"--window", "8"});
  expect_bad_input(args, {"window = 8"});
  args = stereo_args(path("tiny.png"), path("tiny.png"));  // 40 x 30 px
  args.insert(args.end(), {"--window", "41"});
  expect_bad_input(args, {"too small", "window 41", "tiny.png"});
  args = stereo_args(path("l.png"), path("r.png"));
  args[6] = "0";  // --num-disparities 0: an empty range
  expect_bad_input(args, {"num-disparities = 0"});
  args = stereo_args(path("l.png"), path("r.png"));
  args[6] = "-4";
  expect_bad_input(args, {"num-disparities = -4"});
  args = stereo_args(path("l.png"), path("r.png"));
  args.insert(args.end(), {"--threads", "0"});
  expect_bad_input(args, {"threads = 0"});
  args = stereo_args(path("l.png"), path("r.png"));
  args.insert(args.end(), {"--subpixel-fit", "cubic"});
  expect_bad_input(args, {"subpixel-fit = cubic"});
  expect_bad_input({"stereo", "--left", path("l.png")}, {"--right"});
  expect_bad_input({"stereo", "--left", path("l.png"), "--right", path("r.png"),
                    "--num-disparities", "16", "--disparity-out", path("out.txt")},
                   {"out.txt", ".pfm"});
  expect_bad_input({"stereo", "--left", path("l.png"), "--right", path("r.png"),
                    "--num-disparities", "16", "--disparity-out", path("nofolder/out.pfm")},
                   {"nofolder"});
  expect_bad_input(
      {"stereo", "--left", path("l.png"), "--right", path("r.png"), "--num-disparities", "16",
       "--disparity-out", path("out.pfm"), "--cloud-out", path("out.pcd")},
      {"--calib"});
  expect_bad_input(
      {"stereo", "--left", path("l.png"), "--right", path("r.png"), "--num-disparities", "16",
       "--disparity-out", path("out.pfm"), "--calib", path("nocalib.yaml")},
      {"nocalib.yaml"});
  expect_bad_input({"frobnicate"}, {"frobnicate"});
}

TEST_F(CliTest, DemoCloudLiesOnTheSceneGeometry) {
  // The built-in pipeline: the board of the demo scene is 4 m ahead; its points in the cloud
  // must be there, and the disparity must agree with the rendered truth.
  const Outcome r = run({"demo", "--out", path("demo")});
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  for (const char* k : {"disparity_pfm", "disparity_png", "cloud_pcd", "left", "right", "calib"}) {
    ASSERT_TRUE(fs::exists(j[k].get<std::string>())) << k;
  }
  EXPECT_LT(j["against_truth"]["bad1_valid_pct"].get<double>(), 1.0);
  EXPECT_GT(j["against_truth"]["density_pct"].get<double>(), 80.0);
  // The figure's per-pixel breakdown (the data gnuplot draws) counts what the JSON reports.
  ASSERT_EQ(j["figure_failure"], "");
  const cv::Mat fig = cv::imread(j["figure"].get<std::string>());
  EXPECT_EQ(fig.cols, 1800);
  const std::string rejection = read_file(path("demo/figures/data/stereo_rejection.f32"));
  ASSERT_EQ(rejection.size(), 616u * 472u * sizeof(float));
  std::map<int, long> per_reason;
  for (std::size_t i = 0; i < rejection.size(); i += sizeof(float)) {
    float v;
    std::memcpy(&v, rejection.data() + i, sizeof v);
    ++per_reason[static_cast<int>(v)];
  }
  EXPECT_EQ(per_reason[0], j["pixels"]["valid"].get<long>());
  EXPECT_EQ(per_reason[1], j["pixels"]["border"].get<long>());
  EXPECT_EQ(per_reason[2], j["pixels"]["removed"]["texture"].get<long>());
  EXPECT_EQ(per_reason[6], j["pixels"]["removed"]["competitive"].get<long>());
  EXPECT_GT(per_reason[6], 1000);
  const auto cloud = stereo::read_pcd(j["cloud_pcd"].get<std::string>());
  ASSERT_EQ(cloud.width, 616u);
  ASSERT_EQ(cloud.height, 472u);
  // A pixel on the board beside the opening (x = 0.75 m, 0.3 m above the camera, Z = 4 m).
  const stereo::DemoScene scene = stereo::make_demo_scene();
  const double f = scene.calibration.K_left(0, 0), cx = scene.calibration.K_left(0, 2),
               cy = scene.calibration.K_left(1, 2);
  int on_board = 0;
  for (double X : {-0.8, -0.7, 0.7, 0.8}) {
    for (double Y : {-0.6, -0.3, 0.3, 0.6}) {
      const int u = static_cast<int>(std::lround(cx + f * X / 4.0)),
                v = static_cast<int>(std::lround(cy + f * Y / 4.0));
      const pcl::PointXYZ& p = cloud.at(u, v);
      if (!std::isfinite(p.z)) continue;
      ++on_board;
      EXPECT_NEAR(p.z, 4.0, 0.05) << u << "," << v;
      EXPECT_NEAR(p.x, X, 0.02);
      EXPECT_NEAR(p.y, Y, 0.02);
    }
  }
  EXPECT_GE(on_board, 12);
  // The same pair through `gridwalk stereo` with the calibration the demo wrote and a depth range.
  const Outcome s = run({"stereo", "--left", j["left"], "--right", j["right"], "--calib",
                         j["calib"], "--depth-range", "1:10", "--window", "15", "--disparity-out",
                         path("again.pfm"), "--cloud-out", path("again.pcd")});
  ASSERT_EQ(s.code, 0) << s.err;
  const cv::Mat1f a = stereo::read_pfm(j["disparity_pfm"].get<std::string>()),
                  b = stereo::read_pfm(path("again.pfm"));
  EXPECT_EQ(std::memcmp(a.data, b.data, a.total() * sizeof(float)), 0);
}

TEST_F(CliTest, StereoEvalAndBenchPrintTheirContracts) {
  const std::string dataset = std::string(GRIDWALK_SHARED_DIR) + "/datasets/middlebury/tsukuba";
  if (!fs::exists(dataset)) GTEST_SKIP() << dataset << " not found (../shared is absent)";
  Outcome r = run({"stereo", "--left", dataset + "/imL.png", "--right", dataset + "/imR.png",
                   "--num-disparities", "16", "--disparity-out", path("tsukuba.pfm")});
  ASSERT_EQ(r.code, 0) << r.err;
  r = run({"stereo-eval", "--dataset", dataset, "--disparity", path("tsukuba.pfm")});
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json e = nlohmann::json::parse(r.out);
  for (const char* region : {"nonocc", "all", "disc"}) {
    for (const char* key : {"density_pct", "bad0.5_valid_pct", "bad1_valid_pct", "bad2_valid_pct",
                            "bad1_all_pct", "rms_px"}) {
      EXPECT_TRUE(e[region].contains(key)) << region << "." << key;
    }
  }
  EXPECT_GE(e["nonocc"]["density_pct"].get<double>(), 89.3);
  EXPECT_LE(e["nonocc"]["bad1_valid_pct"].get<double>(), 3.79);
  EXPECT_NEAR(e["nonocc"]["bad1_all_pct"].get<double>(),
              100 - e["nonocc"]["density_pct"].get<double>() *
                        (1 - e["nonocc"]["bad1_valid_pct"].get<double>() / 100),
              1e-6);
  expect_bad_input(
      {"stereo-eval", "--dataset", path("nowhere"), "--disparity", path("tsukuba.pfm")},
      {"nowhere"});

  r = run({"bench", "stereo", "--left", dataset + "/imL.png", "--right", dataset + "/imR.png",
           "--num-disparities", "16", "--runs", "3"});
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json b = nlohmann::json::parse(r.out);
  for (const char* key : {"width", "height", "num_disparities", "window", "threads",
                          "gridwalk_ms_median", "opencv_stereobm_ms_median", "ratio"}) {
    EXPECT_TRUE(b.contains(key)) << key;
  }
  EXPECT_EQ(b["width"], 384);
  EXPECT_EQ(b["threads"], 1);
  EXPECT_NEAR(b["ratio"].get<double>(),
              b["gridwalk_ms_median"].get<double>() / b["opencv_stereobm_ms_median"].get<double>(),
              1e-9);
  expect_bad_input({"bench", "stereo", "--left", dataset + "/imL.png", "--right",
                    dataset + "/imR.png", "--num-disparities", "20"},
                   {"num-disparities = 20"});
}

class CliMapTest : public CliTest {
 protected:
  // A small dataset: three views of one gate at 320 x 240.
  void render_dataset(const std::string& name) {
    write_bytes_atomically(
        path("scene.yaml"),
        "gates:\n  - {x: 3.0, thickness: 0.05, board_width: 2.0, board_height: 2.0, opening_width: "
        "1.0,\n"
        "     opening_height: 1.2, opening_center_y: 0.0, opening_bottom: 0.0}\n");
    // Camera 1.2 m up looking along +x (x right = -y, y down = -z), stepping forward.
    write_bytes_atomically(path("poses.txt"),
                           "0 0.0 0 1.2 0.5 -0.5 0.5 -0.5\n1 0.2 0 1.2 0.5 -0.5 0.5 -0.5\n2 0.4 "
                           "0.05 1.2 0.5 -0.5 0.5 -0.5\n");
    const Outcome r = run({"render", "--scene", path("scene.yaml"), "--poses", path("poses.txt"),
                           "--out", path(name), "--width", "320", "--height", "240"});
    ASSERT_EQ(r.code, 0) << r.err;
  }
  // `frames` views: the three rendered ones repeated, the camera creeping forward.
  void make_long_dataset(const std::string& name, int frames) {
    render_dataset("data");
    fs::copy(path("data"), path(name), fs::copy_options::recursive);
    std::string poses;
    for (int i = 0; i < frames; ++i)
      poses += std::to_string(i) + " " + std::to_string(0.001 * i) + " 0 1.2 0.5 -0.5 0.5 -0.5\n";
    write_bytes_atomically(path(name + "/poses.txt"), poses);
    for (int i = 3; i < frames; ++i) {
      char file[16];
      std::snprintf(file, sizeof(file), "%06d", i);
      for (const char* side : {"left", "right"}) {
        fs::copy_file(path(name + "/" + side + "/00000" + std::to_string(i % 3) + ".png"),
                      path(name + "/" + side + "/" + file + ".png"));
      }
    }
  }
  std::vector<std::string> map_args(const std::string& dataset, const std::string& out) const {
    return {"map",          "--dataset", path(dataset),
            "--out",        path(out),   "--grid=1.5:4.5,-1.2:1.2,-0.2:2.2",
            "--resolution", "0.04"};
  }
};

TEST_F(CliMapTest, RenderMapAndCompareWriteWhatTheyPromise) {
  render_dataset("data");
  for (const char* f : {"data/calib.yaml", "data/poses.txt", "data/scene.yaml",
                        "data/left/000002.png", "data/right/000000.png", "data/depth/000001.pfm"}) {
    EXPECT_TRUE(fs::exists(path(f))) << f;
  }
  auto args = map_args("data", "map");
  args.push_back("--octomap");
  const Outcome r = run(args);
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(read_file(path("map/summary.json")));
  EXPECT_EQ(nlohmann::json::parse(r.out), j);
  EXPECT_EQ(j["frames"], 3);
  EXPECT_EQ(j["cells"], 76 * 61 * 61);
  EXPECT_GT(j["occupied_cells"].get<long>(), 1000);
  EXPECT_EQ(j["figure_failures"].size(), 0u) << j["figure_failures"].dump();
  ASSERT_EQ(j["figures"].size(), 2u);
  for (const auto& f : j["figures"])
    EXPECT_GT(cv::imread(path("map/" + f.get<std::string>())).cols, 600) << f;
  EXPECT_GT(j["ms_per_frame_median"].get<double>(), 0.0);
  EXPECT_GE(j["octomap_agreement"]["known_agreement"].get<double>(), 0.95);
  const auto cloud = stereo::read_pcd(path("map/occupied.pcd"));
  EXPECT_EQ(static_cast<long>(cloud.size()), j["occupied_cells"].get<long>());
  for (const char* f : {"map/map.bt", "map/map.gwm", "map/octomap.bt", "map/slices/top.png",
                        "map/slices/labels_top.png"}) {
    EXPECT_TRUE(fs::exists(path(f))) << f;
  }
  const Outcome c = run({"compare", path("map/map.gwm"), path("map/octomap.bt"), "--truth",
                         path("scene.yaml"), "--tolerance-cells", "1"});
  ASSERT_EQ(c.code, 0) << c.err;
  const nlohmann::json cj = nlohmann::json::parse(c.out);
  EXPECT_GE(cj["a_vs_truth"]["precision"].get<double>(), 0.9);
  EXPECT_GE(cj["b_vs_truth"]["precision"].get<double>(), 0.9);
  EXPECT_GE(cj["known_agreement"].get<double>(), 0.95);
  // The .bt written from the dense map holds exactly its cells.
  const Outcome self = run({"compare", path("map/map.gwm"), path("map/map.bt")});
  ASSERT_EQ(self.code, 0) << self.err;
  EXPECT_EQ(nlohmann::json::parse(self.out)["occupied_jaccard"].get<double>(), 1.0);
  // Resuming adds the frames again to the saved counters.
  args = map_args("data", "map2");
  args.insert(args.end(), {"--resume", path("map/map.gwm")});
  const Outcome again = run(args);
  ASSERT_EQ(again.code, 0) << again.err;
  EXPECT_EQ(nlohmann::json::parse(again.out)["frames_in_map"], 6);
}

TEST_F(CliMapTest, MapStoppedByCtrlCWritesTheFramesSoFar) {
  // 400 views (the three rendered ones repeated); with the OctoMap cross-check the run takes long
  // enough to be interrupted part way.
  make_long_dataset("many", 400);
  auto args = map_args("many", "map");
  args.push_back("--octomap");
  std::string cmd = quote(GRIDWALK_EXE);
  for (const std::string& a : args) cmd += " " + quote(a);
  const std::string script =
      cmd + " >" + quote(path("o.txt")) + " 2>" + quote(path("e.txt")) +
      " & pid=$!; i=0; while [ $i -lt 2400 ] && ! grep -q 'map: [1-9]' " + quote(path("e.txt")) +
      "; do sleep 0.1; i=$((i+1)); done; kill -INT $pid; wait $pid; echo $? >" +
      quote(path("rc.txt"));
  ASSERT_EQ(std::system(("sh -c " + quote(script)).c_str()), 0);
  const std::string err = read_file(path("e.txt"));
  ASSERT_EQ(std::stoi(read_file(path("rc.txt"))), 130) << err;
  EXPECT_NE(err.find("interrupted after"), std::string::npos) << err;
  const nlohmann::json j = nlohmann::json::parse(read_file(path("map/summary.json")));
  EXPECT_EQ(j["interrupted"], true);
  EXPECT_GT(j["frames"].get<int>(), 0);
  EXPECT_LT(j["frames"].get<int>(), 400);
  EXPECT_EQ(j["frames_in_map"], j["frames"]);
  // The saved map resumes: the frames so far, then the three of the small dataset.
  const Outcome c = run({"compare", path("map/map.gwm"), path("map/map.bt")});
  ASSERT_EQ(c.code, 0) << c.err;
  EXPECT_EQ(nlohmann::json::parse(c.out)["occupied_jaccard"].get<double>(), 1.0);
  auto again = map_args("data", "map2");
  again.insert(again.end(), {"--resume", path("map/map.gwm")});
  const Outcome r = run(again);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["frames_in_map"].get<int>(), j["frames"].get<int>() + 3);
  for (const auto& e : fs::directory_iterator(path("map")))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
}

// kill -9 part way through a run with checkpoints: the map file left is complete, and resuming
// from it at the frame it holds gives, byte for byte, the map of an uninterrupted run.
TEST_F(CliMapTest, MapKilledPartWayResumesFromItsCheckpointWithNothingLost) {
  make_long_dataset("many", 200);
  auto args = map_args("many", "killed");
  args.insert(args.end(), {"--checkpoint", "10", "--octomap", "--no-figures"});
  std::string cmd = quote(GRIDWALK_EXE);
  for (const std::string& a : args) cmd += " " + quote(a);
  const std::string script =
      cmd + " >/dev/null 2>" + quote(path("e.txt")) +
      " & pid=$!; i=0; while [ $i -lt 2400 ] && ! grep -q 'map: [2-9][0-9]/' " +
      quote(path("e.txt")) +
      "; do sleep 0.05; i=$((i+1)); done; kill -9 $pid; wait $pid; echo $? >" +
      quote(path("rc.txt"));
  ASSERT_EQ(std::system(("sh -c " + quote(script)).c_str()), 0);
  ASSERT_EQ(std::stoi(read_file(path("rc.txt"))), 137) << read_file(path("e.txt"));
  EXPECT_FALSE(fs::exists(path("killed/summary.json"))) << "the run was meant to die part way";
  // The checkpoint: a complete map of a multiple of 10 frames, no temporary file beside it.
  const Outcome c = run({"compare", path("killed/map.gwm"), path("killed/map.gwm")});
  ASSERT_EQ(c.code, 0) << c.err;
  for (const auto& e : fs::directory_iterator(path("killed")))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
  const long done = map::DenseGridMap::load(path("killed/map.gwm")).frames();
  EXPECT_EQ(done % 10, 0);
  EXPECT_GE(done, 20);
  EXPECT_LT(done, 200);
  auto resume = map_args("many", "resumed");
  resume.insert(resume.end(), {"--resume", path("killed/map.gwm"), "--first-frame",
                               std::to_string(done), "--no-figures"});
  const Outcome r = run(resume);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["frames_in_map"].get<int>(), 200);
  auto whole = map_args("many", "whole");
  whole.push_back("--no-figures");
  ASSERT_EQ(run(whole).code, 0);
  EXPECT_EQ(read_file(path("resumed/map.gwm")), read_file(path("whole/map.gwm")))
      << "killed after frame " << done << " and resumed: not the uninterrupted map";
}

TEST_F(CliMapTest, BadFramesAreReportedAndTheRestMapped) {
  render_dataset("data");
  fs::remove(path("data/left/000001.png"));
  write_bytes_atomically(path("data/right/000002.png"), "garbage");
  const Outcome r = run(map_args("data", "map"));
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["frames"], 1);
  ASSERT_EQ(j["frames_failed"].size(), 2u);
  EXPECT_EQ(j["frames_failed"][0]["frame"], 1);
  EXPECT_NE(j["frames_failed"][0]["reason"].get<std::string>().find("left/000001.png"),
            std::string::npos);
  EXPECT_NE(j["frames_failed"][1]["reason"].get<std::string>().find("right/000002.png"),
            std::string::npos);
  EXPECT_NE(r.err.find("skipping frame 1"), std::string::npos);
  // With no good frame at all: an error, exit 2.
  fs::remove(path("data/left/000000.png"));
  const Outcome none = run(map_args("data", "map3"));
  EXPECT_EQ(none.code, 2);
  EXPECT_NE(none.err.find("no frame"), std::string::npos) << none.err;
}

// A copy of the shared KITTI excerpt with only its first `frames` frames, at
// ROOT/sequences/06 (the official download's layout, poses at ROOT/poses/06.txt).
std::string kitti_copy(const fs::path& root, int frames) {
  const fs::path from = fs::path(GRIDWALK_SHARED_DIR) / "datasets/kitti/odometry_06_0-50";
  fs::create_directories(root / "sequences" / "06" / "image_0");
  fs::create_directories(root / "sequences" / "06" / "image_1");
  fs::create_directories(root / "poses");
  fs::copy_file(from / "poses/06.txt", root / "poses/06.txt");
  fs::copy_file(from / "sequences/06/calib.txt", root / "sequences/06/calib.txt");
  for (int i = 0; i < frames; ++i) {
    char name[16];
    std::snprintf(name, sizeof(name), "%06d.png", i);
    for (const char* side : {"image_0", "image_1"})
      fs::copy_file(from / "sequences/06" / side / name, root / "sequences/06" / side / name);
  }
  return (root / "sequences" / "06").string();
}

TEST_F(CliMapTest, RealSequencesMapAsTheyAre) {
  const std::string euroc =
      std::string(GRIDWALK_SHARED_DIR) + "/datasets/euroc/V1_01_easy_frames21-60";
  if (!fs::exists(euroc)) GTEST_SKIP() << "the shared EuRoC excerpt is absent";
  const Outcome r = run({"map", "--dataset", euroc, "--poses", euroc + "/groundtruth_body_tum.txt",
                         "--out", path("euroc"), "--no-figures"});
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(read_file(path("euroc/summary.json")));
  EXPECT_EQ(j["dataset_format"], "euroc");
  EXPECT_EQ(j["layout"], "sparse");
  EXPECT_EQ(j["frames"], 40);
  EXPECT_LT(j["pose_gap_max_s"].get<double>(), 0.003);
  ASSERT_EQ(j["world_from_first_camera"].size(), 16u);
  EXPECT_NEAR(j["world_from_first_camera"][11].get<double>(), 0.926, 0.01);  // camera z (Vicon)
  EXPECT_DOUBLE_EQ(j["world_from_first_camera"][15].get<double>(), 1.0);
  EXPECT_NEAR(j["band"][1].get<double>(), 2.19, 0.02);  // sqrt(0.02 f B / 0.2 px)
  EXPECT_GT(j["occupied_cells"].get<long>(), 5000);
  EXPECT_GT(j["memory_bytes"].get<long>(), 4 * j["cells"].get<long>());
  EXPECT_EQ(static_cast<long>(stereo::read_pcd(path("euroc/occupied.pcd")).size()),
            j["occupied_cells"].get<long>());
  // The .bt holds the sparse map's cells exactly.
  const Outcome c = run({"compare", path("euroc/map.gwm"), path("euroc/map.bt")});
  ASSERT_EQ(c.code, 0) << c.err;
  EXPECT_EQ(nlohmann::json::parse(c.out)["occupied_jaccard"].get<double>(), 1.0);
  // The floor of the Vicon room is z = 0: most occupied cells lie on it.
  const auto cloud = stereo::read_pcd(path("euroc/occupied.pcd"));
  long floor = 0;
  for (const auto& p : cloud.points) floor += std::abs(p.z) < 0.1;
  EXPECT_GT(floor, static_cast<long>(cloud.size()) / 2);
}

TEST_F(CliMapTest, ABatchMapsEachDatasetIntoItsOwnFolderAndNamesTheOneThatFails) {
  if (!fs::exists(std::string(GRIDWALK_SHARED_DIR) + "/datasets/kitti/odometry_06_0-50"))
    GTEST_SKIP() << "the shared KITTI excerpt is absent";
  // Two downloads whose sequences share the folder name 06, and a third without calib.txt.
  const std::string a = kitti_copy(path("a"), 3), b = kitti_copy(path("b"), 3);
  const std::string bad = kitti_copy(path("bad"), 2);
  fs::remove(bad + "/calib.txt");
  // One frame's right image of another size: reported and skipped, the others mapped.
  cv::imwrite(b + "/image_1/000001.png", cv::Mat1b(100, 200, std::uint8_t{128}));
  auto args =
      std::vector<std::string>{"map",       "--dataset", a,       "--dataset",   b,
                               "--dataset", bad,         "--out", path("batch"), "--no-figures"};
  const Outcome r = run(args);
  EXPECT_EQ(r.code, 2) << r.err;
  const nlohmann::json j = nlohmann::json::parse(read_file(path("batch/batch.json")));
  EXPECT_EQ(nlohmann::json::parse(r.out), j);
  ASSERT_EQ(j["datasets"].size(), 3u);
  EXPECT_EQ(j["mapped"], 2);
  EXPECT_EQ(j["failed"], 1);
  const nlohmann::json& da = j["datasets"][0];
  const nlohmann::json& db = j["datasets"][1];
  const nlohmann::json& dbad = j["datasets"][2];
  EXPECT_EQ(da["name"], "a_sequences_06");
  EXPECT_EQ(db["name"], "b_sequences_06");
  EXPECT_EQ(dbad["name"], "bad_sequences_06");
  EXPECT_EQ(da["status"], "mapped");
  EXPECT_EQ(da["frames"], 3);
  EXPECT_EQ(db["frames"], 2);
  EXPECT_EQ(db["frames_failed"], 1);
  EXPECT_EQ(dbad["status"], "failed");
  EXPECT_NE(dbad["reason"].get<std::string>().find("has no calib.txt"), std::string::npos);
  EXPECT_NE(r.err.find("failed: KITTI sequence"), std::string::npos) << r.err;
  const nlohmann::json sb =
      nlohmann::json::parse(read_file(path("batch/b_sequences_06/summary.json")));
  ASSERT_EQ(sb["frames_failed"].size(), 1u);
  EXPECT_EQ(sb["frames_failed"][0]["frame"], 1);
  EXPECT_NE(sb["frames_failed"][0]["reason"].get<std::string>().find("200x100"), std::string::npos)
      << sb["frames_failed"][0]["reason"];
  EXPECT_EQ(sb["dataset_format"], "kitti");
  EXPECT_NEAR(sb["world_from_first_camera"][11].get<double>(), 1.65, 0.1);
  EXPECT_FALSE(fs::exists(path("batch/06")));
  // Two jobs at once: the same maps, byte for byte.
  args[8] = path("batch2");
  args.insert(args.end(), {"--jobs", "2"});
  EXPECT_EQ(run(args).code, 2);
  for (const char* name : {"a_sequences_06", "b_sequences_06"}) {
    EXPECT_EQ(read_file(path(std::string("batch/") + name + "/map.gwm")),
              read_file(path(std::string("batch2/") + name + "/map.gwm")))
        << name;
  }
  // A folder of sequences is a batch too.
  const Outcome f = run({"map", "--dataset", path("a/sequences"), "--dataset", path("b/sequences"),
                         "--out", path("batch3"), "--no-figures", "--band", "5:9"});
  EXPECT_EQ(f.code, 0) << f.err;
  EXPECT_EQ(nlohmann::json::parse(read_file(path("batch3/batch.json")))["mapped"], 2);
  // Bad options are refused before anything is read or written.
  expect_bad_input({"map", "--dataset", a, "--dataset", b, "--out", path("batch4"), "--jobs", "0"},
                   {"--jobs = 0"});
  expect_bad_input({"map", "--dataset", a, "--dataset", b, "--out", path("batch4"), "--poses",
                    path("a/poses/06.txt")},
                   {"--poses goes with one dataset"});
  EXPECT_FALSE(fs::exists(path("batch4")));
  expect_bad_input({"map", "--dataset", bad, "--out", path("one")},
                   {"bad/sequences/06 has no calib.txt"});
  EXPECT_FALSE(fs::exists(path("one")));
}

TEST_F(CliMapTest, OdometryWritesTheTrajectoryAndItsErrorsAndMapsWithIt) {
  if (!fs::exists(std::string(GRIDWALK_SHARED_DIR) + "/datasets/kitti/odometry_06_0-50"))
    GTEST_SKIP() << "the shared KITTI excerpt is absent";
  const std::string seq = kitti_copy(path("k"), 20);
  // One right image of another size: that frame is lost and named, the rest tracked.
  cv::imwrite(seq + "/image_1/000012.png", cv::Mat1b(100, 200, std::uint8_t{128}));
  const Outcome r = run({"odometry", "--dataset", seq, "--out", path("odo")});
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(read_file(path("odo/summary.json")));
  EXPECT_EQ(nlohmann::json::parse(r.out), j);
  EXPECT_EQ(j["frames"], 20);
  ASSERT_GE(j["frames_lost"].size(), 1u);
  EXPECT_EQ(j["frames_lost"][0]["frame"], 12);
  EXPECT_NE(j["frames_lost"][0]["note"].get<std::string>().find("200x100"), std::string::npos)
      << j["frames_lost"][0]["note"];
  EXPECT_LE(j["frames_lost"].size(), 2u) << "the frame after it has landmarks again";
  EXPECT_GT(j["path_length_m"].get<double>(), 20.0);
  EXPECT_LT(j["translational_error_pct"].get<double>(), 2.0);
  EXPECT_LT(j["ate_rmse_m"].get<double>(), 0.2);
  EXPECT_GT(j["ms_per_frame_median"].get<double>(), 0.0);
  for (const char* k :
       {"rotational_error_deg_per_m", "final_position_error_m", "segments", "disparity_offset_px"})
    EXPECT_TRUE(j.contains(k)) << k;
  // The poses: KITTI rows and TUM lines of the same 20 poses, the first the identity.
  const PoseFile rows = parse_pose_file(read_file(path("odo/poses_kitti.txt")), "rows");
  const PoseFile tum = parse_pose_file(read_file(path("odo/poses.tum")), "tum");
  EXPECT_EQ(rows.format, PoseFileFormat::kKitti);
  EXPECT_EQ(tum.format, PoseFileFormat::kTum);
  ASSERT_EQ(rows.poses.size(), 20u);
  ASSERT_EQ(tum.poses.size(), 20u);
  EXPECT_LT((rows.poses[0].X_WS.matrix() - Eigen::Matrix4d::Identity()).norm(), 1e-9);
  EXPECT_LT((rows.poses[19].X_WS.matrix() - tum.poses[19].X_WS.matrix()).norm(), 1e-6);
  EXPECT_GT(rows.poses[19].X_WS.translation().z(), 20.0);  // about 1.2 m a frame forward
  EXPECT_TRUE(fs::exists(path("odo/figures/trajectory.png")));
  // The map with those poses, and with the odometry in one run: the same cells within a few %.
  auto map_with = [&](std::vector<std::string> extra, const std::string& out) {
    std::vector<std::string> args = {"map", "--dataset", seq, "--out", path(out), "--no-figures"};
    args.insert(args.end(), extra.begin(), extra.end());
    const Outcome m = run(args);
    EXPECT_EQ(m.code, 0) << m.err;
    return nlohmann::json::parse(read_file(path(out + "/summary.json")));
  };
  const nlohmann::json a = map_with({"--poses", path("odo/poses_kitti.txt")}, "m1");
  const nlohmann::json b = map_with({"--odometry"}, "m2");
  const nlohmann::json c = map_with({}, "m3");  // the ground truth's
  EXPECT_EQ(b["poses_source"], "stereo odometry");
  EXPECT_TRUE(b["odometry"].contains("translational_error_pct"));
  EXPECT_TRUE(fs::exists(path("m2/poses_kitti.txt")));
  const double n_a = a["occupied_cells"].get<double>(), n_b = b["occupied_cells"].get<double>(),
               n_c = c["occupied_cells"].get<double>();
  EXPECT_NEAR(n_a, n_b, 0.02 * n_c);
  EXPECT_NEAR(n_b, n_c, 0.05 * n_c);
  expect_bad_input({"odometry", "--dataset", path("nowhere"), "--out", path("o2")}, {"nowhere"});
  expect_bad_input({"odometry", "--dataset", seq, "--out", path("o2"), "--threads", "0"},
                   {"threads = 0"});
  expect_bad_input({"map", "--dataset", seq, "--out", path("o2"), "--odometry", "--poses",
                    path("odo/poses_kitti.txt")},
                   {"--odometry = with --poses"});
  EXPECT_FALSE(fs::exists(path("o2")));
}

TEST_F(CliMapTest, BadScenesPosesAndGridsAreNamed) {
  write_bytes_atomically(path("bad_scene.yaml"),
                         "gates:\n  - {x: 3.0, thickness: 0.05, board_width: 2.0}\n");
  write_bytes_atomically(path("poses.txt"), "0 0 0 1.2 0.5 -0.5 0.5 -0.5\n");
  write_bytes_atomically(path("bad_poses.txt"), "0 0 0 1.2 0.5 -0.5 0.5\n");
  write_bytes_atomically(path("ok_scene.yaml"), "boxes: []\n");
  expect_bad_input({"render", "--scene", path("bad_scene.yaml"), "--poses", path("poses.txt"),
                    "--out", path("x")},
                   {"bad_scene.yaml", "gates[0].board_height: missing"});
  expect_bad_input({"render", "--scene", path("ok_scene.yaml"), "--poses", path("bad_poses.txt"),
                    "--out", path("x")},
                   {"bad_poses.txt line 1", "7 fields"});
  expect_bad_input({"render", "--scene", path("ok_scene.yaml"), "--poses", path("poses.txt"),
                    "--out", path("x"), "--width", "0"},
                   {"width = 0"});
  render_dataset("data");
  auto args = map_args("data", "map");
  args[5] = "--grid=0:1000,0:1000,0:10";
  const double t0 = seconds_now();
  expect_bad_input(args, {"25001x25001x251", "exceeds"});  // at 0.04 m
  EXPECT_LT(seconds_now() - t0, 5.0) << "refused before allocating";
  args = map_args("data", "map");
  args.insert(args.end(), {"--p-thd", "120"});
  expect_bad_input(args, {"p-thd = 120"});
  args = map_args("data", "map");
  args.insert(args.end(), {"--band", "4:2"});
  expect_bad_input(args, {"band far = 2"});
  expect_bad_input({"map", "--dataset", path("nowhere"), "--out", path("map")}, {"nowhere"});
  expect_bad_input({"compare", path("nothing.gwm"), path("data/calib.yaml")}, {"nothing.gwm"});
}

TEST_F(CliTest, PatternWritesTheTrajectoryAndItsChecks) {
  const std::string steps = std::string(GRIDWALK_SOURCE_DIR) + "/datasets/walks/duck_walk.yaml";
  const Outcome r = run({"pattern", "--steps", steps, "--out", path("duck.csv")});
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  for (const char* k :
       {"zmp_error_max_m", "multibody_zmp_error_max_m", "min_support_margin_m", "compute_ms"}) {
    EXPECT_TRUE(j.contains(k)) << k;
  }
  EXPECT_LE(j["zmp_error_max_m"].get<double>(), 0.010);
  EXPECT_GE(j["min_support_margin_m"].get<double>(), 0.020);
  EXPECT_GT(j["zmp_error_max_m_by_preview_model"]["fixed"].get<double>(),
            j["zmp_error_max_m"].get<double>());
  const std::string csv = read_file(path("duck.csv"));
  std::istringstream lines(csv);
  std::string header, line;
  std::getline(lines, header);
  // The run folder's pattern.csv columns first, then the whole body's (one writer for both).
  EXPECT_EQ(header.rfind("t_s,zmp_ref_x_m,zmp_ref_y_m,com_x_m,com_y_m,com_z_m,support,", 0), 0u)
      << header;
  EXPECT_NE(header.find(",LLEG_KNEE_rad,"), std::string::npos);
  EXPECT_NE(header.find(",zmp_multibody_x_m,"), std::string::npos);
  std::vector<std::string> names;
  {
    std::istringstream cells(header);
    std::string cell;
    while (std::getline(cells, cell, ',')) names.push_back(cell);
  }
  auto column = [&](const std::string& name) {
    const auto it = std::find(names.begin(), names.end(), name);
    EXPECT_NE(it, names.end()) << name;
    return static_cast<std::size_t>(it - names.begin());
  };
  const std::size_t base_z = column("base_z_m"), com_x = column("com_x_m"),
                    model_x = column("com_model_x_m");
  long rows = 0;
  double lowest = 1e9, com_gap = 0;
  while (std::getline(lines, line)) {
    ++rows;
    std::istringstream cells(line);
    std::vector<double> v;
    std::string cell;
    while (std::getline(cells, cell, ',')) v.push_back(std::stod(cell));
    ASSERT_EQ(v.size(), names.size()) << "row " << rows;
    lowest = std::min(lowest, v[base_z]);
    com_gap = std::max(com_gap, std::abs(v[model_x] - v[com_x]));
  }
  EXPECT_EQ(rows, j["samples"].get<long>());
  EXPECT_NEAR(lowest, 0.76 - 0.15, 0.03);  // the waist goes down about 0.15 m
  // The multibody model's CoM follows the planned mass point (CoM compensation), within
  // 0.026 m along the path while the trunk bends forward to duck.
  std::printf("pattern: the model's CoM within %.4f m of the mass point\n", com_gap);
  EXPECT_LT(com_gap, 0.035);
}

TEST_F(CliTest, PatternBadInputsAreNamed) {
  const std::string steps = std::string(GRIDWALK_SOURCE_DIR) + "/datasets/walks/flat_walk.yaml";
  write_bytes_atomically(path("missing.yaml"), "steps:\n  - {foot: right, waist_height: 0.7}\n");
  write_bytes_atomically(path("negative.yaml"),
                         "steps:\n  - {foot: right, to: [0.2, -0.095, 0], double_support: -0.1}\n");
  write_bytes_atomically(path("far.yaml"), "steps:\n  - {foot: left, to: [0.9, 0.095, 0]}\n");
  expect_bad_input({"pattern", "--steps", path("missing.yaml"), "--out", path("out.csv")},
                   {"steps[0].to: missing"});
  expect_bad_input({"pattern", "--steps", path("negative.yaml"), "--out", path("out.csv")},
                   {"double_support = -0.1"});
  expect_bad_input({"pattern", "--steps", path("far.yaml"), "--out", path("out.csv")},
                   {"step 0", "left leg", "out of reach"});
  expect_bad_input({"pattern", "--steps", path("nothing.yaml"), "--out", path("out.csv")},
                   {"nothing.yaml"});
  expect_bad_input(
      {"pattern", "--steps", steps, "--out", path("out.csv"), "--preview-model", "magic"},
      {"preview-model = magic"});
  const std::string jvrc = std::string(GRIDWALK_SHARED_DIR) + "/datasets/jvrc1/urdf/jvrc1.urdf";
  if (fs::exists(jvrc)) {
    expect_bad_input({"pattern", "--steps", steps, "--out", path("out.csv"), "--robot", jvrc},
                     {"jvrc1.urdf", "no joint LLEG_HIP_Y"});
    // With its configuration: the legs' numerical IK, a pattern within 1 cm of its ZMP.
    const std::string config = std::string(GRIDWALK_SOURCE_DIR) + "/datasets/robots/jvrc1.yaml";
    const Outcome r = run({"pattern", "--steps", steps, "--out", path("jvrc.csv"), "--robot", jvrc,
                           "--robot-config", config});
    ASSERT_EQ(r.code, 0) << r.err;
    const nlohmann::json j = nlohmann::json::parse(r.out);
    EXPECT_LT(j["zmp_error_max_m"].get<double>(), 0.01) << r.out;
    EXPECT_GT(j["min_support_margin_m"].get<double>(), 0.0) << r.out;
    // The project's configuration does not fit JVRC-1: every field it lacks is named.
    expect_bad_input(
        {"pattern", "--steps", steps, "--out", path("out.csv"), "--robot", jvrc, "--robot-config",
         std::string(GRIDWALK_SOURCE_DIR) + "/datasets/robots/gridwalker.yaml"},
        {"gridwalker.yaml", "legs.left.joints[0] = LLEG_HIP_Y", "cameras.left"});
  }
  write_bytes_atomically(path("five.yaml"),
                         "legs:\n  left: {joints: [LLEG_HIP_Y, LLEG_HIP_R, LLEG_HIP_P, LLEG_KNEE, "
                         "LLEG_ANKLE_P]}\n");
  expect_bad_input(
      {"pattern", "--steps", steps, "--out", path("out.csv"), "--robot-config", path("five.yaml")},
      {"five.yaml", "legs.left.joints: 5 joints"});
  expect_bad_input({"pattern", "--steps", steps, "--out", path("out.csv"), "--robot-config",
                    path("absent.yaml")},
                   {"absent.yaml", "cannot be read"});
  write_bytes_atomically(path("broken.urdf"), "<robot name='x'><link name='a'>");
  expect_bad_input(
      {"pattern", "--steps", steps, "--out", path("out.csv"), "--robot", path("broken.urdf")},
      {"broken.urdf"});
}

// A board whose 0.4 x 0.9 m opening no posture passes, and a wall behind it.
constexpr const char* kSmallOpeningScene =
    "gates:\n  - {x: 4.0, thickness: 0.05, board_width: 2.0, board_height: 2.0, opening_width: "
    "0.4, opening_height: 0.9, opening_center_y: 0.0, opening_bottom: 0.0}\n"
    "boxes:\n  - {min: [8.0, -3.0, 0.0], max: [8.2, 3.0, 3.0]}\n";

TEST_F(CliTest, SimulateWritesTheRunItsMapAndTheFigureData) {
  // A board whose 0.4 x 0.9 m opening no posture passes: the robot stops in front of it.
  write_bytes_atomically(path("small.yaml"), kSmallOpeningScene);
  const Outcome r = run({"simulate", "--scene", path("small.yaml"), "--out", path("sim"),
                         "--map-end", "5.5", "--max-time", "40"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("left"), std::string::npos) << "no progress lines: " << r.err;
  const nlohmann::json j = nlohmann::json::parse(read_file(path("sim/summary.json")));
  EXPECT_EQ(j["gates_total"], 1);
  EXPECT_EQ(j["gates_passed"], 0);
  EXPECT_EQ(j["stopped"], true);
  EXPECT_NE(j["stop_reason"].get<std::string>().find("no posture passes"), std::string::npos);
  EXPECT_EQ(j["fell"], false);
  EXPECT_EQ(j["scene_contacts"], 0);
  EXPECT_GT(j["min_clearance_m"].get<double>(), 0.08);
  EXPECT_LT(j["final_x_m"].get<double>(), 4.0);
  ASSERT_GT(j["steps"].size(), 5u);
  for (const char* k : {"t", "x", "waist_height_m", "robot_width_m", "robot_height_m",
                        "free_width_m", "free_height_m"}) {
    EXPECT_TRUE(j["steps"][0].contains(k)) << k;
  }
  double shares = 0;
  for (const auto& kv : j["stage_share"].items()) shares += kv.value().get<double>();
  EXPECT_NEAR(shares, 1.0, 1e-6);
  // The trace has a row every 5 ms of the simulated time.
  const std::string trace = read_file(path("sim/trace.csv"));
  const long rows = static_cast<long>(std::count(trace.begin(), trace.end(), '\n')) - 1;
  EXPECT_NEAR(rows, j["sim_time_s"].get<double>() / 0.005, 2);
  // The .bt holds the native map's cells exactly (read back by OctoMap in compare).
  const Outcome c = run({"compare", path("sim/map.gwm"), path("sim/map.bt")});
  ASSERT_EQ(c.code, 0) << c.err;
  EXPECT_EQ(nlohmann::json::parse(c.out)["occupied_jaccard"].get<double>(), 1.0);
  // Occupied cells lie in the map space, and some on the board's face (x 4.0).
  const auto cloud = stereo::read_pcd(path("sim/occupied.pcd"));
  ASSERT_GT(cloud.size(), 1000u);
  long on_board = 0;
  for (const auto& p : cloud.points) {
    EXPECT_GE(p.x, 3.5 - 0.02);
    EXPECT_LE(p.x, 5.5 + 0.02);
    on_board += std::abs(p.x - 4.0) < 0.04;
  }
  EXPECT_GT(on_board, 500);
  for (const char* f :
       {"sim/fig13_space.csv", "sim/fig13_steps.csv", "sim/fig13_gates.csv", "sim/scene.yaml"}) {
    EXPECT_TRUE(fs::exists(path(f))) << f;
  }
  // truth.tum: the left camera at every mapped view, in time order; against the trace's base
  // (another output of the physics) at the same time: the head's camera ahead of the root (up
  // to 0.4 m with the trunk bent), left of it (0.072 m; up to 0.38 m with it twisted) and above
  // it (0.38 to 0.57 m over the paper's run), looking ahead.
  const std::vector<StampedPose> cams = read_tum(path("sim/truth.tum"));
  EXPECT_EQ(static_cast<int>(cams.size()), j["frames"].get<int>());
  // estimate.tum: the map's poses of the same views, on the robot's own estimate (the default):
  // their RMSE against truth.tum is the summary's, and small.
  EXPECT_EQ(j["pose_source"], "estimated");
  const std::vector<StampedPose> map_cams = read_tum(path("sim/estimate.tum"));
  ASSERT_EQ(map_cams.size(), cams.size());
  double sq = 0;
  for (std::size_t k = 0; k < cams.size(); ++k)
    sq += (map_cams[k].X_WS.translation() - cams[k].X_WS.translation()).squaredNorm();
  const double rmse = std::sqrt(sq / static_cast<double>(cams.size()));
  EXPECT_NEAR(rmse, j["camera_position_rmse_m"].get<double>(), 1e-6);
  EXPECT_GT(rmse, 0.0);
  EXPECT_LT(rmse, 0.02);
  EXPECT_LT(j["final_position_error_m"].get<double>(), 0.03);
  // paths.csv: the root at every view, its errors the distances between its columns.
  {
    std::istringstream pc(read_file(path("sim/paths.csv")));
    std::string line;
    std::getline(pc, line);
    EXPECT_EQ(line.rfind("t_s,true_x_m,true_y_m,true_z_m,estimate_x_m", 0), 0u) << line;
    std::size_t n_rows = 0;
    while (std::getline(pc, line)) {
      std::vector<double> v;
      std::istringstream f(line);
      for (std::string cell; std::getline(f, cell, ',');) v.push_back(std::stod(cell));
      ASSERT_EQ(v.size(), 12u) << line;
      const Eigen::Vector3d t(v[1], v[2], v[3]), e(v[4], v[5], v[6]), o(v[7], v[8], v[9]);
      EXPECT_NEAR(v[10], (e - t).norm(), 1e-6);
      EXPECT_NEAR(v[11], (o - t).norm(), 1e-6);
      ++n_rows;
    }
    EXPECT_EQ(n_rows, cams.size());
  }
  std::map<long, std::array<double, 3>> base;  // trace rows by 5 ms tick
  {
    std::istringstream tr(trace);
    std::string line;
    std::getline(tr, line);
    while (std::getline(tr, line)) {
      std::istringstream f(line);
      std::string col[4];
      for (std::string& v : col) std::getline(f, v, ',');
      base[std::lround(std::stod(col[0]) / 0.005)] = {std::stod(col[1]), std::stod(col[2]),
                                                      std::stod(col[3])};
    }
  }
  int matched = 0;
  for (std::size_t k = 0; k < cams.size(); ++k) {
    if (k > 0) {
      EXPECT_GE(cams[k].stamp, cams[k - 1].stamp);
    }
    const auto it = base.lower_bound(std::lround(cams[k].stamp / 0.005));
    if (it == base.end()) continue;
    const Eigen::Vector3d cam = cams[k].X_WS.translation();
    EXPECT_GT(cam.x() - it->second[0], 0.0) << "view " << k;
    EXPECT_LT(cam.x() - it->second[0], 0.45) << "view " << k;
    EXPECT_GT(cam.y() - it->second[1], 0.0) << "view " << k;
    EXPECT_LT(cam.y() - it->second[1], 0.4) << "view " << k;
    EXPECT_GT(cam.z() - it->second[2], 0.3) << "view " << k;
    EXPECT_LT(cam.z() - it->second[2], 0.65) << "view " << k;
    EXPECT_GT(cams[k].X_WS.linear().col(2).x(), 0.9) << "view " << k;  // the optical axis
    ++matched;
  }
  EXPECT_GT(matched, 10);
  // The space command reads the saved map: at the board the free height is the opening's.
  const Outcome sp = run({"space", "--map", path("sim/map.gwm"), "--from", "4.02", "--to", "4.02"});
  ASSERT_EQ(sp.code, 0) << sp.err;
  std::istringstream lines(sp.out);
  std::string header, row;
  std::getline(lines, header);
  std::getline(lines, row);
  EXPECT_EQ(header, "x_m,free_height_m,left_y_m,right_y_m,free_width_m");
  const double free_height = std::stod(row.substr(row.find(',') + 1));
  EXPECT_LE(free_height, 0.9 + 0.02) << row;
  // ... and plans on it: from feet side by side at 3.0 m to a goal at 3.3 m, the lateral path
  // first (its first station where the robot stands), a step ending at the goal (within its
  // 0.02 m), then the sole behind coming beside the one ahead (half a step further at most).
  const Outcome pl = run({"space", "--map", path("sim/map.gwm"), "--from", "3.0", "--to", "3.0",
                          "--plan-from", "3.0", "--plan-goal", "3.3"});
  ASSERT_EQ(pl.code, 0) << pl.err;
  EXPECT_EQ(pl.err.rfind("path at x 3 y 0: levels 0/0", 0), 0u) << pl.err;
  EXPECT_NE(pl.err.find("goal reached"), std::string::npos) << pl.err;
  std::vector<double> ends;
  for (std::size_t at = pl.err.find("step to x "); at != std::string::npos;
       at = pl.err.find("step to x ", at + 1))
    ends.push_back(std::stod(pl.err.substr(at + 10)));
  ASSERT_GE(ends.size(), 2u) << pl.err;
  const double at_goal = ends[ends.size() - 2];
  EXPECT_GE(at_goal, 3.3 - 0.02) << pl.err;  // 3.3
  EXPECT_LE(at_goal, 3.3 + 1e-9) << pl.err;
  EXPECT_GT(ends.back(), at_goal) << pl.err;  // 3.35
  EXPECT_LE(ends.back(), 3.3 + 0.5 * 0.25 + 1e-9) << pl.err;
}

// The gate simulation's report: figures as PNG and SVG, and index.html opened in headless
// Chromium: the 3D view drew (pixels off the background), holds as many occupied cells as
// OctoMap reads from the run's map.bt, and raised no error; gridwalk report rebuilds the same page.
TEST_F(CliTest, SimulateReportOpensInHeadlessChromium) {
  write_bytes_atomically(path("small.yaml"), kSmallOpeningScene);
  const Outcome r = run({"simulate", "--scene", path("small.yaml"), "--out", path("sim"),
                         "--map-end", "5.5", "--max-time", "12"});
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["report_failures"].size(), 0u) << j.dump();
  EXPECT_EQ(j["report_figures"], 8);
  for (const char* f : {"fig13", "fig13_top", "paths", "zmp_com", "attitude", "snapshots",
                        "map_cells", "map_slices"}) {
    const cv::Mat png = cv::imread(path(std::string("sim/report/") + f + ".png"));
    EXPECT_GT(png.cols, 600) << f;
    EXPECT_GT(png.rows, 300) << f;
    EXPECT_NE(read_file(path(std::string("sim/report/") + f + ".svg")).find("<svg"),
              std::string::npos)
        << f;
  }
  const std::string html = read_file(path("sim/report/index.html"));
  EXPECT_NE(html.find("id=\"gridwalk-data\""), std::string::npos);
  for (const char* remote : {"src=\"http", "href=\"http", "url(http", "src=\"//"})
    EXPECT_EQ(html.find(remote), std::string::npos) << remote << ": the report must open offline";
  // gridwalk report rebuilds the same page from the run folder.
  const Outcome rep = run({"report", path("sim")});
  ASSERT_EQ(rep.code, 0) << rep.err;
  EXPECT_EQ(read_file(path("sim/report/index.html")), html);
  const Outcome bad = run({"report", path("nothing")});
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("no summary.json"), std::string::npos) << bad.err;
  // OctoMap's count of the occupied cells.
  const Outcome c = run({"compare", path("sim/map.gwm"), path("sim/map.bt")});
  ASSERT_EQ(c.code, 0) << c.err;
  const long occupied = nlohmann::json::parse(c.out)["counts"]["a_occupied_b_occupied"].get<long>();
  ASSERT_GT(occupied, 1000);

  const char* env = std::getenv("GRIDWALK_CHROMIUM");
  const std::string chromium = env && *env ? env : "/usr/bin/chromium";
  if (!fs::exists(chromium))
    GTEST_SKIP() << chromium << " is not installed (Debian's chromium; GRIDWALK_CHROMIUM names "
                 << "another): the browser check is skipped";
  const std::string flags =
      " --headless --no-sandbox --disable-gpu --no-first-run --disable-background-networking "
      "--disable-component-update --disable-sync --enable-unsafe-swiftshader "
      "--window-size=1400,1300 --virtual-time-budget=15000 --user-data-dir=";
  const std::string url = "file://" + fs::absolute(path("sim/report/index.html")).string();
  const std::string dump = quote(chromium) + flags + quote(path("profile1")) +
                           " --enable-logging=stderr --v=0 --dump-dom " + quote(url) + " >" +
                           quote(path("dom.html")) + " 2>" + quote(path("console.txt"));
  ASSERT_EQ(std::system(("timeout 120 sh -c " + quote(dump)).c_str()), 0)
      << read_file(path("console.txt"));
  const std::string dom = read_file(path("dom.html"));
  const auto attribute = [&](const std::string& name) -> std::string {
    const std::size_t at = dom.find(name + "=\"");
    if (at == std::string::npos) return "";
    const std::size_t begin = at + name.size() + 2;
    return dom.substr(begin, dom.find('"', begin) - begin);
  };
  EXPECT_EQ(attribute("data-errors"), "") << "errors in the page";
  ASSERT_NE(attribute("data-rendered-pixels"), "") << "the 3D view did not draw:\n"
                                                   << read_file(path("console.txt"));
  const long pixels = std::stol(attribute("data-rendered-pixels"));
  EXPECT_GT(pixels, 50000) << "the 3D view is (nearly) blank";
  EXPECT_EQ(std::stol(attribute("data-cells")), occupied);
  // The console: nothing uncaught, no error.
  std::istringstream console(read_file(path("console.txt")));
  std::string line;
  while (std::getline(console, line)) {
    if (line.find("CONSOLE") == std::string::npos) continue;
    EXPECT_EQ(line.find("Uncaught"), std::string::npos) << line;
    EXPECT_EQ(line.find("rror"), std::string::npos) << line;
  }
  // A screenshot for people, kept in the build's Testing folder.
  const std::string shot = std::string(GRIDWALK_TESTING_DIR) + "/report_screenshot.png";
  const std::string take = quote(chromium) + flags + quote(path("profile2")) +
                           " --screenshot=" + quote(shot) + " " + quote(url) + " >/dev/null 2>&1";
  ASSERT_EQ(std::system(("timeout 120 sh -c " + quote(take)).c_str()), 0);
  const cv::Mat png = cv::imread(shot);
  EXPECT_EQ(png.cols, 1400);
  EXPECT_EQ(png.rows, 1300);
}

// gridwalk walk leaves the run's data and its figures: postures every 0.1 s of the simulated
// time, the footsteps of the step file, and the attitude, ZMP/CoM and snapshot figures.
// Another robot through its configuration: JVRC-1's flat walk in physics, its feet, gains and
// sole bricks from datasets/robots/jvrc1.yaml.
TEST_F(CliTest, WalkTakesARobotConfiguration) {
  const std::string jvrc = std::string(GRIDWALK_SHARED_DIR) + "/datasets/jvrc1/urdf/jvrc1.urdf";
  if (!fs::exists(jvrc)) GTEST_SKIP() << jvrc << " not found (../shared is absent)";
  const std::string src = GRIDWALK_SOURCE_DIR;
  const Outcome r = run({"walk", "--steps", src + "/datasets/walks/jvrc1_flat_walk.yaml", "--robot",
                         jvrc, "--robot-config", src + "/datasets/robots/jvrc1.yaml", "--out",
                         path("jw"), "--no-figures"});
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(read_file(path("jw/summary.json")));
  EXPECT_EQ(j["fell"], false) << j["fall_reason"];
  EXPECT_LT(j["max_trunk_tilt_deg"].get<double>(), 4.0);
  EXPECT_LT(j["max_slip_m"].get<double>(), 0.01);
  EXPECT_EQ(j["contact_stiffness"].get<double>(), 1e6);  // its soles.stiffness
}

TEST_F(CliTest, WalkWritesItsDataAndFigures) {
  const std::string steps = std::string(GRIDWALK_SOURCE_DIR) + "/datasets/walks/flat_walk.yaml";
  const Outcome r = run({"walk", "--steps", steps, "--out", path("walk")});
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["fell"], false);
  EXPECT_EQ(j["figure_failures"].size(), 0u) << j["figure_failures"].dump();
  ASSERT_EQ(j["figures"].size(), 3u);
  for (const auto& f : j["figures"]) EXPECT_GT(cv::imread(f.get<std::string>()).cols, 600) << f;
  const nlohmann::json postures = nlohmann::json::parse(read_file(path("walk/postures.json")));
  EXPECT_NEAR(static_cast<double>(postures["times"].size()),
              std::floor(j["sim_time_s"].get<double>() / 0.1 + 1e-6) + 1, 1);
  EXPECT_EQ(postures["poses"][0].size(), postures["links"].size());
  // flat_walk.yaml: the start soles and then its steps.
  const std::string plan = read_file(steps);
  long planned = 0;
  for (std::size_t at = plan.find("foot:"); at != std::string::npos;
       at = plan.find("foot:", at + 1))
    ++planned;
  const std::string feet = read_file(path("walk/footsteps.csv"));
  EXPECT_EQ(static_cast<long>(std::count(feet.begin(), feet.end(), '\n')) - 1, planned + 2);
}

TEST_F(CliTest, SimulateStoppedByCtrlCWritesCompleteReadableOutputs) {
  const std::string out = path("sim");
  const std::string script = quote(GRIDWALK_EXE) + " simulate --out " + quote(out) + " >" +
                             quote(path("o.txt")) + " 2>" + quote(path("e.txt")) +
                             " & pid=$!; sleep 8; kill -INT $pid; wait $pid; echo $? >" +
                             quote(path("rc.txt"));
  ASSERT_EQ(std::system(("sh -c " + quote(script)).c_str()), 0);
  EXPECT_EQ(std::stoi(read_file(path("rc.txt"))), 130) << read_file(path("e.txt"));
  EXPECT_NE(read_file(path("e.txt")).find("interrupted"), std::string::npos);
  const nlohmann::json j = nlohmann::json::parse(read_file(path("sim/summary.json")));
  EXPECT_EQ(j["interrupted"], true);
  EXPECT_EQ(j["stopped"], true);
  EXPECT_NE(j["stop_reason"].get<std::string>().find("interrupted"), std::string::npos);
  EXPECT_GT(j["sim_time_s"].get<double>(), 1.0);
  EXPECT_LT(j["sim_time_s"].get<double>(), 40.0);
  // The map files hold the same cells; the trace has every 5 ms row, each complete.
  const Outcome c = run({"compare", path("sim/map.gwm"), path("sim/map.bt")});
  ASSERT_EQ(c.code, 0) << c.err;
  EXPECT_EQ(nlohmann::json::parse(c.out)["occupied_jaccard"].get<double>(), 1.0);
  std::istringstream trace(read_file(path("sim/trace.csv")));
  std::string line;
  std::getline(trace, line);
  const long columns = static_cast<long>(std::count(line.begin(), line.end(), ',')) + 1;
  long rows = 0;
  while (std::getline(trace, line)) {
    ++rows;
    ASSERT_EQ(static_cast<long>(std::count(line.begin(), line.end(), ',')) + 1, columns) << rows;
  }
  EXPECT_NEAR(rows, j["sim_time_s"].get<double>() / 0.005, 2);
  for (const auto& e : fs::directory_iterator(out))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
}

TEST_F(CliTest, SimulateAndSpaceBadInputsAreNamed) {
  write_bytes_atomically(path("typo.yaml"), "gates:\n  - {x: 4.0, widht: 1.0}\n");
  write_bytes_atomically(path("junk.gwm"), "not a map");
  const std::string out = path("sim");
  expect_bad_input({"simulate", "--scene", path("nothing.yaml"), "--out", out}, {"nothing.yaml"});
  expect_bad_input({"simulate", "--scene", path("typo.yaml"), "--out", out},
                   {"typo.yaml", "gates[0].widht", "unknown key"});
  expect_bad_input({"simulate", "--out", out, "--frames-per-step", "0"}, {"frames-per-step = 0"});
  expect_bad_input({"simulate", "--out", out, "--map-end", "2"}, {"map-end x = 2", "3.5"});
  expect_bad_input({"simulate", "--out", out, "--max-time", "-1"}, {"max-time = -1"});
  expect_bad_input({"simulate", "--out", out, "--goal", "20"}, {"goal x = 20", "11.35"});
  expect_bad_input({"simulate", "--out", out, "--goal", "5,1.5"}, {"goal y = 1.5", "-1 to 1"});
  expect_bad_input({"simulate", "--out", out, "--map-width", "0"}, {"map-width = 0"});
  expect_bad_input({"simulate", "--out", out, "--silhouette-bin", "-0.04"},
                   {"--silhouette-bin) = -0.04"});
  expect_bad_input({"simulate", "--out", out, "--check-transitions", "maybe"},
                   {"--check-transitions"});
  expect_bad_input({"simulate", "--out", out, "--gaze", "-0.1"}, {"gaze (--gaze) = -0.1"});
  expect_bad_input({"simulate", "--out", out, "--gaze", "1.5"}, {"gaze (--gaze) = 1.5", "1 rad"});
  expect_bad_input({"simulate", "--out", out, "--band", "4:2"}, {"band far = 2"});
  expect_bad_input({"simulate", "--out", out, "--band", "4"}, {"--band = 4"});
  expect_bad_input({"simulate", "--out", out, "--pose-source", "gps"}, {"pose source = gps"});
  expect_bad_input({"simulate", "--out", out, "--depth-source", "lidar"},
                   {"depth source = lidar"});
  // Robot configurations: missing, naming what the URDF lacks, cameras that are no pair.
  expect_bad_input({"simulate", "--out", out, "--robot-config", path("nothing.yaml")},
                   {"robot configuration", "nothing.yaml", "cannot be read"});
  write_bytes_atomically(path("eyes.yaml"), "cameras: {left: EYE_L, right: CAMERA_R_OPTICAL}\n");
  expect_bad_input({"simulate", "--out", out, "--robot-config", path("eyes.yaml")},
                   {"eyes.yaml", "cameras.left = EYE_L"});
  write_bytes_atomically(path("pair.yaml"),
                         "cameras: {left: CAMERA_R_OPTICAL, right: CAMERA_L_OPTICAL}\n");
  expect_bad_input({"simulate", "--out", out, "--robot-config", path("pair.yaml")},
                   {"pair.yaml", "cameras.right = CAMERA_L_OPTICAL", "beside CAMERA_R_OPTICAL"});
  EXPECT_FALSE(fs::exists(out)) << "the output folder was made for a run that did not start";
  expect_bad_input({"space", "--map", path("nothing.gwm")}, {"nothing.gwm"});
  expect_bad_input({"space", "--map", path("junk.gwm")}, {"junk.gwm"});
}

// --- The bad inputs of tests/BAD_INPUT.md not covered above --------------------------------

std::string calibration_yaml(int width, int height, const std::string& k1_first,
                             const std::string& t_first) {
  return "%YAML:1.0\n---\nimage_width: " + std::to_string(width) +
         "\nimage_height: " + std::to_string(height) +
         "\nK1: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ " + k1_first +
         ", 0., 80., 0., 200., 60., 0., 0., 1. ]\n"
         "D1: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n   data: [ 0., 0., 0., 0., 0. ]\n"
         "K2: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 200., 0., 80., 0., "
         "200., 60., 0., 0., 1. ]\n"
         "D2: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n   data: [ 0., 0., 0., 0., 0. ]\n"
         "R: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 1., 0., 0., 0., 1., 0., "
         "0., 0., 1. ]\n"
         "T: !!opencv-matrix\n   rows: 3\n   cols: 1\n   dt: d\n   data: [ " +
         t_first + ", 0., 0. ]\n";
}

TEST_F(CliTest, BadImagesAreNamed) {
  write_bytes_atomically(path("empty.png"), "");
  const std::string png = read_file(path("l.png"));
  write_bytes_atomically(path("half.png"), png.substr(0, png.size() / 2));
  cv::Mat1w deep(120, 160, std::uint16_t{1000});
  ASSERT_TRUE(cv::imwrite(path("deep.png"), deep));
  expect_bad_input(stereo_args(path("empty.png"), path("r.png")),
                   {"image file is empty", "empty.png"});
  expect_bad_input(stereo_args(path("half.png"), path("r.png")),
                   {"not an image (or truncated)", "half.png"});
  expect_bad_input(stereo_args(path("l.png"), path("deep.png")),
                   {"deep.png", "16-bit samples", "8-bit"});
  expect_bad_input({"bench", "stereo", "--left", path("l.png"), "--right", path("narrow.png"),
                    "--num-disparities", "16", "--runs", "1"},
                   {"image sizes differ"});
  expect_bad_input({"bench", "stereo", "--left", path("l.png"), "--right", path("r.png"),
                    "--num-disparities", "16", "--runs", "0"},
                   {"--runs = 0"});
}

TEST_F(CliTest, BadCalibrationsAreNamed) {
  auto stereo_with = [&](const std::string& calib) {
    std::vector<std::string> a = stereo_args(path("l.png"), path("r.png"));
    a.insert(a.end(), {"--calib", path(calib)});
    return a;
  };
  write_bytes_atomically(path("ok.yaml"), calibration_yaml(160, 120, "200.", "-0.1"));
  ASSERT_EQ(run(stereo_with("ok.yaml")).code, 0) << "the template must be a good calibration";
  fs::remove(path("out.pfm"));
  fs::remove(path("out.png"));
  const std::string ok = read_file(path("ok.yaml"));
  write_bytes_atomically(path("cut.yaml"), ok.substr(0, ok.size() / 3));
  write_bytes_atomically(path("nan.yaml"), calibration_yaml(160, 120, ".nan", "-0.1"));
  write_bytes_atomically(path("inf.yaml"), calibration_yaml(160, 120, "200.", "-.inf"));
  write_bytes_atomically(path("zero_t.yaml"), calibration_yaml(160, 120, "200.", "0."));
  write_bytes_atomically(path("other_size.yaml"), calibration_yaml(640, 480, "200.", "-0.1"));
  expect_bad_input(stereo_with("cut.yaml"), {"cut.yaml"});
  // A malformed document OpenCV's parser loops on forever (found by fuzzing): named, at once.
  write_bytes_atomically(path("loops.yaml"), read_file(std::string(GRIDWALK_SOURCE_DIR) +
                                                       "/fuzz/regressions/calibration_yaml/"
                                                       "parser_loops_on_malformed_yaml.yaml"));
  expect_bad_input(stereo_with("loops.yaml"), {"loops.yaml", "not YAML"});
  // One yaml-cpp reads but OpenCV's parser loops on (found by the CI's fuzzing run): YAML is now
  // read by yaml-cpp alone, so this is named too (its fields are missing).
  write_bytes_atomically(path("loops2.yaml"),
                         read_file(std::string(GRIDWALK_SOURCE_DIR) +
                                   "/fuzz/regressions/calibration_yaml/"
                                   "opencv_loops_on_yaml_that_yaml_cpp_reads.yaml"));
  expect_bad_input(stereo_with("loops2.yaml"), {"loops2.yaml"});
  expect_bad_input(stereo_with("nan.yaml"), {"nan.yaml", "K1", "finite"});
  expect_bad_input(stereo_with("inf.yaml"), {"inf.yaml", "T"});
  expect_bad_input(stereo_with("zero_t.yaml"), {"zero_t.yaml", "T = [0, 0, 0]"});
  expect_bad_input(stereo_with("other_size.yaml"), {"other_size.yaml", "640x480", "160x120"});
  // Middlebury calib.txt
  fs::create_directories(path("mb_inf"));
  fs::create_directories(path("mb_short"));
  const std::string txt =
      "cam0=[200 0 80; 0 200 60; 0 0 1]\ncam1=[200 0 80; 0 200 60; 0 0 1]\ndoffs=0\n"
      "baseline=BASE\nwidth=160\nheight=120\nndisp=16\n";
  std::string inf = txt;
  inf.replace(inf.find("BASE"), 4, "inf");
  write_bytes_atomically(path("mb_inf/calib.txt"), inf);
  std::string short_txt = txt;
  short_txt.replace(short_txt.find("BASE"), 4, "100");
  short_txt.erase(short_txt.find("height"));
  write_bytes_atomically(path("mb_short/calib.txt"), short_txt);
  expect_bad_input(stereo_with("mb_inf/calib.txt"), {"baseline = inf"});
  expect_bad_input(stereo_with("mb_short/calib.txt"), {"height = missing"});
}

TEST_F(CliTest, BadMapFilesAreNamed) {
  write_bytes_atomically(path("empty.gwm"), "");
  write_bytes_atomically(path("junk.bt"), "# Octomap OcTree binary file\nnot really\n");
  write_bytes_atomically(path("junk.ot"), "garbage");
  expect_bad_input({"compare", path("empty.gwm"), path("empty.gwm")},
                   {"not a gridwalk map file", "empty.gwm"});
  expect_bad_input({"space", "--map", path("empty.gwm")}, {"empty.gwm"});
  expect_bad_input({"compare", path("junk.bt"), path("junk.bt")}, {"junk.bt", "OctoMap"});
  expect_bad_input({"compare", path("junk.ot"), path("junk.ot")}, {"junk.ot", "OctoMap"});
  expect_bad_input({"compare", path("missing.bt"), path("missing.bt")}, {"missing.bt"});
}

TEST_F(CliTest, BadStepFilesAreNamed) {
  const std::string out = path("out.csv");
  const std::string head = "steps:\n  - {foot: right, to: [0.25, -0.095, 0]";
  const std::vector<std::pair<std::string, std::vector<std::string>>> cases = {
      {"steps: [\n  - {foot: right", {"not YAML"}},
      {"steps:\n  - {foot: right, to: [.nan, -0.095, 0]}\n", {"steps[0].to", "finite"}},
      {head + ", single_support: 0}\n", {"single_support = 0"}},
      {head + ", single_support: .inf}\n", {"single_support", "finite"}},
      {"view_control: maybe\n" + head + "}\n", {"view_control: expected true or false"}},
      {"steps:\n  - {foot: [1], to: [0.25, -0.095, 0]}\n", {"steps[0].foot"}},
      {head + ", speed: 2}\n", {"speed: unknown key"}},
      {"stand_before: -1\n" + head + "}\n", {"stand_before = -1"}},
      {"", {"empty"}},
  };
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const std::string file = path("steps" + std::to_string(i) + ".yaml");
    write_bytes_atomically(file, cases[i].first);
    std::vector<std::string> needles = cases[i].second;
    needles.push_back(file);
    SCOPED_TRACE(cases[i].first);
    expect_bad_input({"pattern", "--steps", file, "--out", out}, needles);
    expect_bad_input({"walk", "--steps", file, "--out", path("walk")}, needles);
  }
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(path("walk")));
}

TEST_F(CliTest, BadPosesScenesAndRobotsAreNamed) {
  write_bytes_atomically(path("scene.yaml"), "boxes: []\n");
  write_bytes_atomically(path("inf.txt"), "0 inf 0 1.2 0.5 -0.5 0.5 -0.5\n");
  write_bytes_atomically(path("comments.txt"), "# timestamp tx ty tz qx qy qz qw\n");
  const std::vector<std::string> render = {"render", "--scene",    path("scene.yaml"),
                                           "--out",  path("data"), "--poses"};
  auto with = [](std::vector<std::string> a, const std::string& v) {
    a.push_back(v);
    return a;
  };
  expect_bad_input(with(render, path("inf.txt")), {"inf.txt", "tx = inf"});
  expect_bad_input(with(render, path("comments.txt")), {"no poses in", "comments.txt"});
  expect_bad_input(with(render, path("missing.txt")), {"missing.txt"});
  // Scenes: a non-finite number, a word where a flag belongs, a number where a list belongs.
  write_bytes_atomically(path("poses.txt"), "0 0 0 1.2 0.5 -0.5 0.5 -0.5\n");
  for (const auto& [text, needle] : std::vector<std::pair<std::string, std::string>>{
           {"gates:\n  - {x: .inf, thickness: 0.05, board_width: 2.0, board_height: 2.0, "
            "opening_width: 1.0, opening_height: 1.2, opening_center_y: 0.0, opening_bottom: "
            "0.0}\n",
            "gates[0].x = .inf"},
           {"floor: maybe\n", "floor: expected true or false"},
           {"gates: 3\n", "gates: expected a list"}}) {
    write_bytes_atomically(path("bad.yaml"), text);
    SCOPED_TRACE(text);
    expect_bad_input({"render", "--scene", path("bad.yaml"), "--poses", path("poses.txt"), "--out",
                      path("data")},
                     {"bad.yaml", needle});
    expect_bad_input({"simulate", "--scene", path("bad.yaml"), "--out", path("sim")},
                     {"bad.yaml", needle});
  }
  EXPECT_FALSE(fs::exists(path("data")));
  EXPECT_FALSE(fs::exists(path("sim")));
  // Robots.
  const std::string steps = std::string(GRIDWALK_SOURCE_DIR) + "/datasets/walks/flat_walk.yaml";
  write_bytes_atomically(path("empty.urdf"), "");
  write_bytes_atomically(path("text.urdf"), "<?xml version=\"1.0\"?>\n<notarobot/>\n");
  for (const char* urdf : {"nope.urdf", "empty.urdf", "text.urdf"}) {
    expect_bad_input({"walk", "--steps", steps, "--robot", path(urdf), "--out", path("walk")},
                     {urdf});
    expect_bad_input({"simulate", "--robot", path(urdf), "--out", path("sim")}, {urdf});
  }
  EXPECT_FALSE(fs::exists(path("walk")));
  // Soles too soft for the robot's weight (JVRC-1's at the physics' default stiffness): named
  // before anything is written.
  const std::string jvrc = std::string(GRIDWALK_SHARED_DIR) + "/datasets/jvrc1/urdf/jvrc1.urdf";
  if (fs::exists(jvrc)) {
    std::ifstream in(std::string(GRIDWALK_SOURCE_DIR) + "/datasets/robots/jvrc1.yaml");
    std::string config((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::size_t at = config.find("stiffness: 1.0e6");
    ASSERT_NE(at, std::string::npos);
    config.replace(at, 16, "stiffness: 1.0e5");
    write_bytes_atomically(path("soft.yaml"), config);
    const std::vector<std::string> needles = {"holds the robot on one sole with 320 N m/rad",
                                              "soles.stiffness"};
    expect_bad_input({"walk", "--steps", std::string(GRIDWALK_SOURCE_DIR) +
                      "/datasets/walks/jvrc1_flat_walk.yaml", "--robot", jvrc, "--robot-config",
                      path("soft.yaml"), "--out", path("walk")},
                     needles);
    expect_bad_input({"simulate", "--robot", jvrc, "--robot-config", path("soft.yaml"), "--out",
                      path("sim")},
                     needles);
    // --contact-stiffness over the configuration's.
    expect_bad_input({"walk", "--steps", std::string(GRIDWALK_SOURCE_DIR) +
                      "/datasets/walks/jvrc1_flat_walk.yaml", "--robot", jvrc, "--robot-config",
                      std::string(GRIDWALK_SOURCE_DIR) + "/datasets/robots/jvrc1.yaml",
                      "--contact-stiffness", "1e5", "--out", path("walk")},
                     needles);
    EXPECT_FALSE(fs::exists(path("walk")));
    EXPECT_FALSE(fs::exists(path("sim")));
  }
}

TEST_F(CliTest, ZeroAndNegativeValuesAreNamed) {
  const std::string steps = std::string(GRIDWALK_SOURCE_DIR) + "/datasets/walks/flat_walk.yaml";
  write_bytes_atomically(path("scene.yaml"), "boxes: []\n");
  write_bytes_atomically(path("poses.txt"), "0 0 0 1.2 0.5 -0.5 0.5 -0.5\n");
  const std::vector<std::pair<std::vector<std::string>, std::vector<std::string>>> cases = {
      {{"walk", "--steps", steps, "--out", path("walk"), "--accuracy", "0"}, {"accuracy = 0"}},
      {{"walk", "--steps", steps, "--out", path("walk"), "--extra-stand", "-1"},
       {"extra-stand = -1"}},
      {{"walk", "--steps", steps, "--out", path("walk"), "--transition-velocity", "0"},
       {"transition"}},
      {{"walk", "--steps", steps, "--out", path("walk"), "--friction", "0"}, {"friction = 0/0"}},
      {{"walk", "--steps", steps, "--out", path("walk"), "--contact-stiffness", "0"},
       {"contact-stiffness = 0"}},
      {{"simulate", "--out", path("sim"), "--friction", "-1"}, {"friction = -1/-0.8"}},
      {{"simulate", "--out", path("sim"), "--max-time", "0"}, {"max-time = 0"}},
      {{"simulate", "--out", path("sim"), "--threads", "0"}, {"threads = 0"}},
      {{"simulate", "--out", path("sim"), "--gaze-step", "10"}, {"gaze-step = 10"}},
      {{"simulate", "--out", path("sim"), "--clearance", "-1"}, {"clearance = -1"}},
      {{"render", "--scene", path("scene.yaml"), "--poses", path("poses.txt"), "--out",
        path("data"), "--vfov", "0"},
       {"vfov_deg = 0"}},
      {{"render", "--scene", path("scene.yaml"), "--poses", path("poses.txt"), "--out",
        path("data"), "--baseline", "0"},
       {"baseline_m = 0"}},
      {{"render", "--scene", path("scene.yaml"), "--poses", path("poses.txt"), "--out",
        path("data"), "--height", "-5"},
       {"height = -5"}},
      {{"bench", "map", "--runs", "0"}, {"--runs = 0"}},
      {{"bench", "map", "--resolution", "0"}, {"resolution = 0"}},
      {{"bench", "map", "--resolution", "0.0005"}, {"exceeds"}},
  };
  for (const auto& [args, needles] : cases) {
    SCOPED_TRACE(args[0] + " " + args.back());
    expect_bad_input(args, needles);
  }
  EXPECT_FALSE(fs::exists(path("walk")));
  EXPECT_FALSE(fs::exists(path("sim")));
  EXPECT_FALSE(fs::exists(path("data")));
}

TEST_F(CliMapTest, ZeroAndNegativeMapValuesAreNamed) {
  render_dataset("data");
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"--resolution", "0"}, "resolution = 0"}, {{"--resolution", "-0.04"}, "resolution = -0.04"},
      {{"--window", "8"}, "window = 8"},         {{"--threads", "0"}, "threads = 0"},
      {{"--band", "0:2"}, "band near = 0"},      {{"--depth-range", "0:10"}, "0:10"},
  };
  for (const auto& [extra, needle] : cases) {
    auto args = map_args("data", "map");
    if (extra[0] == "--resolution") args.erase(args.end() - 2, args.end());
    args.insert(args.end(), extra.begin(), extra.end());
    SCOPED_TRACE(extra[0] + " " + extra[1]);
    expect_bad_input(args, {needle});
  }
  EXPECT_FALSE(fs::exists(path("map")));
  write_bytes_atomically(path("junk.gwm"), "not a map at all");
  auto args = map_args("data", "map");
  args.insert(args.end(), {"--resume", path("junk.gwm")});
  expect_bad_input(args, {"junk.gwm"});
  expect_bad_input({"space", "--map", path("junk.gwm"), "--min-observations", "0"}, {"junk.gwm"});
}

// The subcommands (and their own subcommands) a help text lists.
std::vector<std::string> subcommands_of(const std::string& help) {
  std::vector<std::string> out;
  const std::size_t at = help.find("Subcommands:");
  if (at == std::string::npos) return out;
  std::istringstream lines(help.substr(at));
  std::string line;
  const std::regex row(R"(^  ([a-z][a-z-]*)\s{2,}.*)");
  std::smatch m;
  while (std::getline(lines, line))
    if (std::regex_match(line, m, row)) out.push_back(m[1]);
  return out;
}

// docs/cli.md names every command and every option `gridwalk ... --help` lists; every relative
// link in the README and docs/ resolves.
TEST_F(CliTest, EveryCommandAndOptionTheHelpListsIsInTheDocsAndEveryLinkResolves) {
  const fs::path source(GRIDWALK_SOURCE_DIR);
  const std::string doc = read_file((source / "docs" / "cli.md").string());
  const std::regex option(R"(--[a-z][a-z0-9-]*)");
  std::set<std::string> documented;  // every option the page names, whole
  for (std::sregex_iterator it(doc.begin(), doc.end(), option), end; it != end; ++it)
    documented.insert(it->str());
  std::vector<std::string> missing;
  int commands = 0, options = 0;
  auto check = [&](const std::vector<std::string>& command) {
    const Outcome r = run([&] {
      std::vector<std::string> a = command;
      a.push_back("--help");
      return a;
    }());
    EXPECT_EQ(r.code, 0) << command.back();
    std::string name = "gridwalk";
    for (const std::string& c : command) name += " " + c;
    ++commands;
    if (doc.find("`" + name) == std::string::npos) missing.push_back(name);
    std::set<std::string> seen;
    for (std::sregex_iterator it(r.out.begin(), r.out.end(), option), end; it != end; ++it) {
      const std::string o = it->str();
      if (o == "--help" || !seen.insert(o).second) continue;
      ++options;
      if (!documented.count(o)) missing.push_back(name + " " + o);
    }
    return r.out;
  };
  for (const std::string& sub : subcommands_of(run({"--help"}).out)) {
    const std::string help = check({sub});
    for (const std::string& subsub : subcommands_of(help)) check({sub, subsub});
  }
  EXPECT_GE(commands, 18);   // 15 commands, bench's three
  EXPECT_GE(options, 150);  // 193 today
  EXPECT_TRUE(missing.empty()) << missing.size() << " not in docs/cli.md, the first: "
                               << (missing.empty() ? "" : missing.front());
  // Links.
  std::vector<fs::path> pages = {source / "README.md"};
  for (const auto& e : fs::directory_iterator(source / "docs"))
    if (e.path().extension() == ".md") pages.push_back(e.path());
  const std::regex link(R"(\]\(([^)#\s]+)(#[^)]*)?\))");
  int links = 0;
  for (const fs::path& page : pages) {
    const std::string text = read_file(page.string());
    for (std::sregex_iterator it(text.begin(), text.end(), link), end; it != end; ++it) {
      const std::string target = (*it)[1];
      if (target.rfind("http", 0) == 0) continue;
      ++links;
      EXPECT_TRUE(fs::exists(page.parent_path() / target))
          << page.filename() << " links to " << target << ", which does not exist";
    }
  }
  EXPECT_GE(links, 8);
}

}  // namespace
}  // namespace gridwalk
