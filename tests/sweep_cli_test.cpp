// gridwalk courses and gridwalk sweep as a user runs them: the set written, a small sweep over
// every obstacle kind with every outcome asserted, Ctrl-C and --resume, and bad input named.
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fcntl.h>

#include <algorithm>
#include <chrono>
#include <set>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "gridwalk/core/atomic_file.hpp"

extern char** environ;

namespace gridwalk {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct Outcome {
  int code = -1;
  std::string out, err;
};

class SweepCliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("gridwalk_sweep_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  // Starts the program with stdout and stderr into files; returns its pid.
  pid_t start(const std::vector<std::string>& args) const {
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, path("stdout.txt").c_str(),
                                     O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&fa, 2, path("stderr.txt").c_str(),
                                     O_WRONLY | O_CREAT | O_TRUNC, 0644);
    std::vector<std::string> all = {GRIDWALK_EXE};
    all.insert(all.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (std::string& a : all) argv.push_back(a.data());
    argv.push_back(nullptr);
    pid_t pid = 0;
    EXPECT_EQ(posix_spawn(&pid, GRIDWALK_EXE, &fa, nullptr, argv.data(), environ), 0);
    posix_spawn_file_actions_destroy(&fa);
    return pid;
  }
  Outcome finish(pid_t pid) const {
    int status = 0;
    waitpid(pid, &status, 0);
    Outcome r;
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.out = read_file(path("stdout.txt"));
    r.err = read_file(path("stderr.txt"));
    return r;
  }
  Outcome run(const std::vector<std::string>& args) const { return finish(start(args)); }

  void expect_bad(const std::vector<std::string>& args, const std::vector<std::string>& needles,
                  const std::string& untouched) const {
    const Outcome r = run(args);
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    for (const std::string& n : needles)
      EXPECT_NE(r.err.find(n), std::string::npos) << "missing '" << n << "' in: " << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
    if (!untouched.empty()) {
      std::error_code ec;
      const bool empty = !fs::exists(untouched, ec) ||
                         (fs::is_directory(untouched, ec) && fs::is_empty(untouched, ec));
      EXPECT_TRUE(empty) << untouched << " was written";
    }
  }

  fs::path dir_;
};

TEST_F(SweepCliTest, CoursesWritesTheSetItsScenesAndExpectations) {
  const Outcome r = run({"courses", "--out", path("set"), "--count", "30", "--seed", "5"});
  ASSERT_EQ(r.code, 0) << r.err;
  const json printed = json::parse(r.out);
  EXPECT_EQ(printed["courses"], 30);
  const json set = json::parse(read_file(path("set/courses.json")));
  ASSERT_EQ(set["courses"].size(), 30u);
  int stop = 0;
  for (const json& c : set["courses"]) {
    EXPECT_TRUE(fs::exists(path("set/" + c["scene"].get<std::string>())));
    stop += c["expected"] == "stop";
    if (c["expected"] == "stop") {
      const json& b = c["obstacles"][c["blocking"].get<int>()];
      EXPECT_FALSE(b["passable"].get<bool>());
      EXPECT_DOUBLE_EQ(c["stop_before_x_m"].get<double>(), b["x_front_m"].get<double>());
      EXPECT_EQ(c["passed_before"], c["blocking"]);
    }
  }
  EXPECT_EQ(printed["expected_stop"], stop);
  // The same seed, the same set; a scene a simulation reads.
  const Outcome again = run({"courses", "--out", path("again"), "--count", "30", "--seed", "5"});
  ASSERT_EQ(again.code, 0);
  EXPECT_EQ(read_file(path("set/course_017.yaml")), read_file(path("again/course_017.yaml")));
  const Outcome dry = run({"simulate", "--scene", path("set/course_017.yaml"), "--map-width", "3",
                           "--map-end", "14", "--out", path("never"), "--dry-run"});
  EXPECT_EQ(dry.code, 0) << dry.err;
  EXPECT_FALSE(fs::exists(path("never")));
  const json boxed = json::parse(dry.out);
  EXPECT_EQ(boxed["map_layout"], "dense");
  EXPECT_EQ(boxed["goal_rule"], "the map's far end");
  EXPECT_GT(boxed["goal_x_m"].get<double>(), 13.0);
  // No box: a map that grows, the goal past the last obstacle it shows (none yet).
  const Outcome grows = run({"simulate", "--scene", path("set/course_017.yaml"), "--out",
                             path("never"), "--dry-run"});
  ASSERT_EQ(grows.code, 0) << grows.err;
  const json g = json::parse(grows.out);
  EXPECT_EQ(g["map_layout"], "sparse");
  EXPECT_EQ(g["goal_rule"], "past the last obstacle seen");
  EXPECT_TRUE(g["goal_x_m"].is_null());
  // The paper's gates keep the paper's box; a sparse map within a box is asked for by name.
  EXPECT_EQ(json::parse(run({"simulate", "--out", path("never"), "--dry-run"}).out)["map_layout"],
            "dense");
  const json sb = json::parse(run({"simulate", "--scene", path("set/course_017.yaml"),
                                   "--map-end", "14", "--map-layout", "sparse", "--out",
                                   path("never"), "--dry-run"})
                                  .out);
  EXPECT_EQ(sb["map_layout"], "sparse");
  EXPECT_EQ(sb["goal_rule"], "the map's far end");
  EXPECT_FALSE(fs::exists(path("never")));
}

TEST_F(SweepCliTest, BadCoursesAndSweepInputsAreNamed) {
  expect_bad({"courses", "--out", path("a"), "--count", "0"}, {"--count = 0"}, path("a"));
  expect_bad({"courses", "--out", path("a"), "--blocked-share", "2"}, {"blocked-share", "2"},
             path("a"));
  expect_bad({"courses", "--out", path("a"), "--open-sky", "cloudy"},
             {"--open-sky = cloudy (expected textured or plain)"}, path("a"));
  expect_bad({"courses", "--out", path("a"), "--kinds", "board,wall"}, {"obstacle kind = wall"},
             path("a"));
  expect_bad({"courses", "--out", path("a"), "--obstacles", "2:1"}, {"--obstacles = 2:1"},
             path("a"));
  expect_bad({"courses", "--out", path("a"), "--robot-config", path("x.yaml")}, {"x.yaml"},
             path("a"));
  expect_bad({"sweep", "--courses", path("none"), "--out", path("o")}, {"no courses.json"},
             path("o"));
  expect_bad({"simulate", "--out", path("o"), "--map-layout", "octree"},
             {"--map-layout = octree (auto, dense or sparse)"}, path("o"));
  expect_bad({"simulate", "--out", path("o"), "--map-width", "0"}, {"--map-width = 0"}, path("o"));
  ASSERT_EQ(run({"courses", "--out", path("set"), "--count", "2"}).code, 0);
  expect_bad({"sweep", "--courses", path("set"), "--out", path("o"), "--jobs", "0"},
             {"--jobs = 0"}, path("o"));
  expect_bad({"sweep", "--courses", path("set"), "--out", path("o"), "--scene", "x.yaml"},
             {"--scene is the sweep's to set"}, path("o"));
  // An option of simulate's that does not hold: checked once, before any run.
  expect_bad({"sweep", "--courses", path("set"), "--out", path("o"), "--gaze", "7"},
             {"the runs' options do not hold", "gaze"}, path("o/runs"));
  expect_bad({"sweep", "--courses", path("set"), "--out", path("o"), "--no-such-option", "1"},
             {"the runs' options do not hold", "no-such-option"}, path("o/runs"));
  // A courses.json that is not one.
  write_bytes_atomically(path("set/courses.json"), "{\"format\": \"gridwalk courses 1\"}");
  expect_bad({"sweep", "--courses", path("set"), "--out", path("o2")},
             {"courses.json.seed: missing"}, path("o2"));
  // Runs already there: --resume or another --out.
  fs::create_directories(path("o3/runs/course_000"));
  ASSERT_EQ(run({"courses", "--out", path("set2"), "--count", "2"}).code, 0);
  expect_bad({"sweep", "--courses", path("set2"), "--out", path("o3")}, {"already holds runs",
             "--resume"}, "");
}

// A small sweep: ten courses of one obstacle each (the generator's seed 3: corridors and boards
// with two openings to pass; a board, a beam and a corridor blocked), run two at a time;
// interrupted after the first runs, then resumed. Every outcome is asserted: the passable ones
// passed, the others stopped before their obstacle naming it.
TEST_F(SweepCliTest, ASmallSweepGetsEveryCourseRightAndResumesAfterCtrlC) {
  ASSERT_EQ(run({"courses", "--out", path("set"), "--count", "10", "--seed", "3", "--obstacles",
                 "1:1", "--blocked-share", "0.3"})
                .code,
            0);
  const pid_t pid = start({"sweep", "--courses", path("set"), "--out", path("out"), "--jobs", "2"});
  // Ctrl-C once a run has finished.
  for (int i = 0; i < 1200 && !fs::exists(path("out/runs/course_000/exit.json")) &&
                  !fs::exists(path("out/runs/course_001/exit.json"));
       ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  kill(pid, SIGINT);
  const Outcome stopped = finish(pid);
  EXPECT_EQ(stopped.code, 130) << stopped.err;
  EXPECT_NE(stopped.err.find("--resume"), std::string::npos) << stopped.err;
  json partial = json::parse(read_file(path("out/sweep.json")));
  EXPECT_LT(partial["runs_done"].get<int>(), 10);
  const Outcome resumed = run({"sweep", "--courses", path("set"), "--out", path("out"), "--jobs",
                               "2", "--resume"});
  ASSERT_EQ(resumed.code, 0) << resumed.err;
  const json sweep = json::parse(read_file(path("out/sweep.json")));
  EXPECT_EQ(sweep["runs_done"], 10);
  std::set<std::string> kinds;
  for (const json& r : sweep["runs"]) {
    SCOPED_TRACE(r["name"].get<std::string>() + " " + r["kinds"].get<std::string>());
    kinds.insert(r["kinds"].get<std::string>() + "/" + r["expected"].get<std::string>());
    EXPECT_EQ(r["outcome"], r["expected"] == "pass" ? "passed" : "stopped") << r["note"];
    EXPECT_TRUE(fs::exists(path("out/runs/" + r["name"].get<std::string>() + "/report/index.html")));
  }
  EXPECT_EQ(kinds.size(), 5u);  // corridor and two_openings passable; board, beam, corridor blocked
  // The CSV has a row a course; the report links every run.
  const std::string csv = read_file(path("out/sweep.csv"));
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 11);
  const std::string html = read_file(path("out/report/index.html"));
  EXPECT_NE(html.find("../runs/course_009/report/index.html"), std::string::npos);
  EXPECT_NE(html.find("openings.png"), std::string::npos);
  EXPECT_TRUE(fs::exists(path("out/report/openings.png")));
  // Resumed again: nothing to run, the same outcomes.
  const Outcome nothing = run({"sweep", "--courses", path("set"), "--out", path("out"),
                               "--resume", "--no-report"});
  ASSERT_EQ(nothing.code, 0);
  EXPECT_NE(nothing.err.find("0 to run"), std::string::npos) << nothing.err;
  const json again = json::parse(read_file(path("out/sweep.json")));
  for (std::size_t i = 0; i < 10; ++i) EXPECT_EQ(again["runs"][i]["outcome"], sweep["runs"][i]["outcome"]);
}

}  // namespace
}  // namespace gridwalk
