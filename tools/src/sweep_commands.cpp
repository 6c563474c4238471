// gridwalk courses and gridwalk sweep: generated courses, and the gate simulation over them (one
// process per course, N at a time).
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <thread>

#include "cli_util.hpp"
#include "gridwalk/core/atomic_file.hpp"
#include "gridwalk/core/error.hpp"
#include "gridwalk/loco/robot_config.hpp"
#include "gridwalk/loco/robot_model.hpp"
#include "gridwalk/report/sweep_report.hpp"
#include "gridwalk/sim/courses.hpp"
#include "gridwalk/sim/gate_simulation.hpp"
#include "gridwalk/sim/sweep.hpp"

extern char** environ;

namespace gridwalk::tools {
namespace {

namespace fs = std::filesystem;

struct CoursesArgs {
  std::string out, robot, robot_config, kinds;
  int count = 20;
  std::uint64_t seed = 1;
  double blocked_share = sim::CourseDistribution().blocked_share;
  double open_share = sim::CourseDistribution().open_share;
  std::string open_sky = sim::sky_name(sim::CourseDistribution().open_sky);
  std::string obstacles = "1:3";
};

std::string absolute(const std::string& p) {
  return p.empty() ? p : fs::absolute(fs::path(p)).lexically_normal().string();
}

// The gate simulation's options for a robot (its configuration applied), as simulate makes them.
sim::GateSimOptions robot_options(const std::string& robot, const std::string& config) {
  sim::GateSimOptions o;
  o.robot_urdf = robot;
  if (!config.empty()) {
    const loco::RobotModel model =
        loco::RobotModel::load(robot.empty() ? loco::default_robot_path() : robot);
    sim::apply_robot_config(loco::RobotConfig::load(config), model, &o);
  }
  return o;
}

int run_courses(const CoursesArgs& a) {
  sim::CourseDistribution d;
  d.blocked_share = a.blocked_share;
  d.open_share = a.open_share;
  const std::optional<sim::Sky> sky = sim::sky_from_name(a.open_sky);
  if (!sky) throw InputError("--open-sky = " + a.open_sky + " (expected textured or plain)");
  d.open_sky = *sky;
  if (!a.kinds.empty()) {
    d.kinds.clear();
    std::stringstream ss(a.kinds);
    for (std::string k; std::getline(ss, k, ',');) d.kinds.push_back(sim::parse_obstacle_kind(k));
  }
  double lo = 0, hi = 0;
  parse_pair("--obstacles", a.obstacles, &lo, &hi);
  if (lo != std::floor(lo) || hi != std::floor(hi) || lo < 1 || hi < lo || hi > 10)
    throw InputError("--obstacles = " + a.obstacles + " (expected MIN:MAX, whole numbers 1 to 10)");
  d.min_obstacles = static_cast<int>(lo);
  d.max_obstacles = static_cast<int>(hi);
  d.validate();
  if (a.count < 1 || a.count > 100000)
    throw InputError("--count = " + std::to_string(a.count) + " (1 to 100000)");
  sim::CourseSet set;
  set.dir = a.out;
  set.seed = a.seed;
  set.robot = absolute(a.robot);
  set.robot_config = absolute(a.robot_config);
  set.reference = sim::RobotLimits::of(sim::GateSimOptions());
  set.limits = a.robot.empty() && a.robot_config.empty()
                   ? set.reference
                   : sim::RobotLimits::of(robot_options(set.robot, set.robot_config));
  set.distribution = d;
  set.courses = sim::generate_courses(d, set.limits, set.reference, a.seed, a.count);
  sim::write_course_set(set);
  nlohmann::json kinds = nlohmann::json::object();
  int stop = 0, open = 0;
  for (const sim::Course& c : set.courses) {
    stop += !c.expect_pass();
    open += c.setting == sim::CourseSetting::kOpen;
    for (const sim::CourseObstacle& o : c.obstacles) {
      const std::string k = sim::obstacle_kind_name(o.kind);
      kinds[k] = kinds.value(k, 0) + 1;
    }
  }
  print_json({{"courses", set.courses.size()},
              {"expected_pass", static_cast<int>(set.courses.size()) - stop},
              {"expected_stop", stop},
              {"open", open},
              {"obstacles_by_kind", kinds},
              {"robot_limits",
               {{"lowest_height_m", set.limits.lowest_height_m},
                {"narrowest_width_m", set.limits.narrowest_width_m},
                {"standing_height_m", set.limits.standing_height_m},
                {"standard_width_m", set.limits.standard_width_m}}},
              {"out", (fs::path(a.out) / "courses.json").string()}});
  return 0;
}

// --- sweep ---------------------------------------------------------------------------------

struct SweepArgs {
  std::string courses, out;
  int jobs = 2;
  bool resume = false, no_report = false;
  bool no_map_box = false;            // runs without the courses' map box: the map grows
  std::vector<std::string> simulate;  // the options passed on to every run
};

// The options a course sets itself, and which a sweep's own options replace.
const std::set<std::string> kCourseOptions = {"--map-width", "--map-end", "--seed",
                                              "--friction",  "--robot",   "--robot-config"};

std::vector<std::string> course_command(const std::string& exe, const sim::CourseSet& set,
                                        const sim::Course& c, const SweepArgs& a,
                                        const std::string& run_dir, int threads) {
  std::vector<std::string> args = sim::simulate_args(set, c);
  std::set<std::string> given;
  for (const std::string& s : a.simulate)
    if (s.rfind("--", 0) == 0) given.insert(s.substr(0, s.find('=')));
  std::vector<std::string> cmd = {exe, "simulate"};
  for (std::size_t i = 0; i + 1 < args.size(); i += 2) {
    const bool box = args[i] == "--map-width" || args[i] == "--map-end";
    if (!given.count(args[i]) && !(box && a.no_map_box)) cmd.insert(cmd.end(), {args[i], args[i + 1]});
  }
  cmd.insert(cmd.end(), a.simulate.begin(), a.simulate.end());
  if (!given.count("--threads")) cmd.insert(cmd.end(), {"--threads", std::to_string(threads)});
  cmd.insert(cmd.end(), {"--out", run_dir});
  return cmd;
}

std::string shell_line(const std::vector<std::string>& cmd) {
  std::string s;
  for (const std::string& c : cmd) {
    const bool plain = c.find_first_of(" \t'\"$\\") == std::string::npos && !c.empty();
    s += (s.empty() ? "" : " ") + (plain ? c : "'" + c + "'");
  }
  return s;
}

std::string self_exe() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw std::runtime_error("cannot find the gridwalk program (/proc/self/exe)");
  return p.string();
}

// A child process with stdout and stderr into `log`. Returns its pid.
pid_t spawn(const std::vector<std::string>& cmd, const std::string& log) {
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  std::vector<char*> argv;
  for (const std::string& c : cmd) argv.push_back(const_cast<char*>(c.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) throw std::runtime_error("cannot start " + cmd[0] + ": " + std::strerror(rc));
  return pid;
}

// The last line of a log that says what went wrong.
std::string last_error(const std::string& log) {
  std::ifstream in(log);
  std::string line, found, last;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    last = line;
    if (line.find("error") != std::string::npos) found = line;
  }
  return found.empty() ? last : found;
}

// Whether a run folder holds a finished run (not to be run again by --resume).
bool finished(const fs::path& run) {
  try {
    const sim::RunFacts f = sim::read_run_facts(run.string());
    return f.has_exit && (f.exit_code == 0 || f.exit_code == 1 || f.exit_code == 2) &&
           !f.interrupted;
  } catch (const InputError&) {
    return false;  // a damaged record: run it again
  }
}

int run_sweep(const SweepArgs& a) {
  const sim::CourseSet set = sim::read_course_set(a.courses);
  if (a.jobs < 1 || a.jobs > 256)
    throw InputError("--jobs = " + std::to_string(a.jobs) + " (1 to 256)");
  for (const std::string& s : a.simulate) {
    const std::string name = s.substr(0, s.find('='));
    if (name == "--scene" || name == "--out")
      throw InputError("sweep: " + name + " is the sweep's to set (each course's scene, OUT/runs/NAME)");
  }
  const fs::path out(a.out), runs = out / "runs";
  std::error_code ec;
  if (!a.resume && fs::is_directory(runs, ec) && !fs::is_empty(runs, ec))
    throw InputError("--out = " + a.out +
                     " already holds runs (give --resume to go on where it stopped, or another "
                     "--out)");
  const std::string exe = self_exe();
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  const int threads = std::max(1, static_cast<int>(cores) / a.jobs);
  // Every option checked once, on the first course, before anything runs.
  {
    std::vector<std::string> check =
        course_command(exe, set, set.courses.front(), a, (out / "check").string(), threads);
    check.push_back("--dry-run");
    fs::create_directories(out, ec);
    if (!fs::is_directory(out, ec)) throw InputError("--out = " + a.out + " (cannot create the folder)");
    const std::string log = (out / "check.log").string();
    const pid_t pid = spawn(check, log);
    int status = 0;
    while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    if (code != 0) {
      const std::string why = last_error(log);
      fs::remove(log, ec);
      throw InputError("sweep: the runs' options do not hold (" + why + ")");
    }
    fs::remove(log, ec);
  }
  fs::create_directories(runs, ec);
  std::vector<std::size_t> todo;
  for (std::size_t i = 0; i < set.courses.size(); ++i)
    if (!(a.resume && finished(runs / set.courses[i].name))) todo.push_back(i);
  std::cerr << "gridwalk sweep: " << set.courses.size() << " courses, " << todo.size()
            << " to run, " << a.jobs << " at a time (" << threads << " threads each)" << std::endl;

  const double wall0 = now_s();
  struct Job {
    std::size_t course;
    double start;
    std::string log;
  };
  std::map<pid_t, Job> running;
  std::size_t next = 0, done = 0;
  std::map<std::string, int> tally;
  bool stopping = false;
  Progress progress("gridwalk sweep", todo.size());
  while ((next < todo.size() && !stopping) || !running.empty()) {
    if (interrupted() && !stopping) {
      stopping = true;
      std::cerr << "gridwalk sweep: interrupted; waiting for the runs under way to write what "
                   "they have"
                << std::endl;
      for (const auto& kv : running) kill(kv.first, SIGINT);
    }
    while (!stopping && next < todo.size() && static_cast<int>(running.size()) < a.jobs) {
      const sim::Course& c = set.courses[todo[next]];
      const fs::path run = runs / c.name;
      fs::remove_all(run, ec);  // a run again starts clean
      fs::create_directories(run, ec);
      const std::string log = (run / "log.txt").string();
      const std::vector<std::string> cmd = course_command(exe, set, c, a, run.string(), threads);
      write_bytes_atomically((run / "command.sh").string(), shell_line(cmd) + "\n");
      const pid_t pid = spawn(cmd, log);
      running[pid] = Job{todo[next], now_s(), log};
      ++next;
    }
    // Polled, so that an interrupt is seen while the runs go on.
    int status = 0;
    const pid_t pid = waitpid(-1, &status, WNOHANG);
    if (pid == 0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      continue;
    }
    if (pid < 0) {
      if (errno == EINTR) continue;
      break;
    }
    auto it = running.find(pid);
    if (it == running.end()) continue;
    const Job job = it->second;
    running.erase(it);
    const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    const sim::Course& c = set.courses[job.course];
    const fs::path run = runs / c.name;
    sim::write_run_exit(run.string(), code, now_s() - job.start,
                        code == 0 ? std::string() : last_error(job.log));
    ++done;
    sim::RunFacts f;
    try {
      f = sim::read_run_facts(run.string());
    } catch (const InputError& e) {
      f.error = e.what();
    }
    const sim::CourseJudgement j = sim::judge_course(c, f);
    ++tally[sim::run_outcome_name(j.outcome)];
    std::string detail = c.name + " " + sim::run_outcome_name(j.outcome) + "; so far";
    for (const auto& [k, v] : tally) detail += " " + k + " " + std::to_string(v);
    progress.update(done, detail);
  }
  const double wall = now_s() - wall0;
  // Collect every course's run (those not run yet are listed as errors: "not run").
  std::vector<sim::SweepRow> rows;
  for (const sim::Course& c : set.courses) {
    sim::SweepRow r;
    r.course = &c;
    try {
      r.facts = sim::read_run_facts((runs / c.name).string());
    } catch (const InputError& e) {
      r.facts = sim::RunFacts();
      r.facts.error = e.what();
    }
    r.judgement = sim::judge_course(c, r.facts);
    rows.push_back(r);
  }
  std::vector<std::string> given = a.simulate;  // as sweep.json records them
  if (a.no_map_box) given.insert(given.begin(), "--no-map-box");
  sim::write_sweep_results(a.out, set, rows, wall, static_cast<int>(done), a.jobs, given);
  if (!a.no_report) {
    const report::SweepReport rep = report::write_sweep_report(a.out);
    for (const std::string& f : rep.failures)
      std::cerr << "gridwalk sweep: report: not made: " << f << std::endl;
  }
  std::map<std::string, int> outcomes;
  int passable = 0, passed = 0, impassable = 0, right = 0;
  for (const sim::SweepRow& r : rows) {
    ++outcomes[sim::run_outcome_name(r.judgement.outcome)];
    const bool ok = r.judgement.outcome == sim::RunOutcome::kPassed ||
                    r.judgement.outcome == sim::RunOutcome::kStopped;
    (r.course->expect_pass() ? passable : impassable)++;
    (r.course->expect_pass() ? passed : right) += ok;
  }
  print_json({{"courses", rows.size()},
              {"outcomes", outcomes},
              {"passable", {{"courses", passable}, {"passed", passed}}},
              {"impassable", {{"courses", impassable}, {"stopped_right", right}}},
              {"wall_time_s", wall},
              {"sweep", (out / "sweep.json").string()},
              {"report", a.no_report ? "" : (out / "report" / "index.html").string()}});
  if (stopping) {
    std::cerr << "gridwalk sweep: interrupted; gridwalk sweep --resume with the same options goes "
                 "on where it stopped"
              << std::endl;
    return kInterruptedExit;
  }
  return 0;
}

}  // namespace

void add_sweep_commands(CLI::App& app) {
  {
    auto a = std::make_shared<CoursesArgs>();
    CLI::App* sub = app.add_subcommand(
        "courses",
        "generate courses for the gate simulation: scenes of boards, beams, corridors and blocks "
        "drawn from a distribution, each with the outcome the robot's limits make right");
    sub->add_option("--out", a->out, "folder for the scenes (NAME.yaml) and courses.json")
        ->required();
    sub->add_option("--count", a->count, "how many courses")->capture_default_str();
    sub->add_option("--seed", a->seed, "the draw's seed (course i is the same for any --count)")
        ->capture_default_str();
    sub->add_option("--robot", a->robot,
                    "robot URDF the courses are for (default: the project's gridwalker); the "
                    "distribution's heights and widths scale with its planner's postures");
    sub->add_option("--robot-config", a->robot_config, "its configuration (YAML, see datasets/robots/)");
    sub->add_option("--blocked-share", a->blocked_share,
                    "share of courses with one impassable obstacle")
        ->capture_default_str();
    sub->add_option("--open-share", a->open_share,
                    "share of courses in the open: no walls, a textured sky (sky: textured)")
        ->capture_default_str();
    sub->add_option("--open-sky", a->open_sky,
                    "the open courses' sky: textured, or plain (nothing beyond to range: a stop "
                    "saying the map never saw the space there free is right)")
        ->capture_default_str();
    sub->add_option("--kinds", a->kinds,
                    "obstacle kinds, comma-separated: board, two_openings, beam, corridor, block "
                    "(default: all)");
    sub->add_option("--obstacles", a->obstacles, "MIN:MAX obstacles a course")->capture_default_str();
    set_command(sub, [a] { return run_courses(*a); });
  }
  auto a = std::make_shared<SweepArgs>();
  CLI::App* sub = app.add_subcommand(
      "sweep",
      "run the gate simulation on every course of a set (gridwalk courses), N processes at a "
      "time, and write OUT/sweep.json, OUT/sweep.csv and OUT/report/index.html; other options "
      "go to every run as gridwalk simulate's");
  sub->add_option("--courses", a->courses, "the courses' folder (with courses.json)")->required();
  sub->add_option("--out", a->out, "output folder: runs/NAME/ per course, sweep.json, sweep.csv, report/")
      ->required();
  sub->add_option("--jobs", a->jobs, "runs at a time")->capture_default_str();
  sub->add_flag("--resume", a->resume, "go on where an earlier sweep into --out stopped");
  sub->add_flag("--no-report", a->no_report, "do not write OUT/report/");
  sub->add_flag("--no-map-box", a->no_map_box,
                "run the courses without their map box (courses.json's map_end_m, map_width_m): "
                "each run's map grows with what its views reach and its walk ends past the last "
                "obstacle the map shows");
  sub->allow_extras();
  set_command(sub, [a, sub] {
    a->simulate = sub->remaining();
    return run_sweep(*a);
  });
}

}  // namespace gridwalk::tools
