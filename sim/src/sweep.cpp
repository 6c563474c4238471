#include "gridwalk/sim/sweep.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "gridwalk/core/atomic_file.hpp"
#include "gridwalk/core/error.hpp"
#include "gridwalk/loco/step_planner.hpp"

namespace gridwalk::sim {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const json& field(const json& j, const std::string& source, const char* key) {
  if (!j.contains(key)) throw InputError(source + "." + key + ": missing");
  return j.at(key);
}
double number(const json& j, const std::string& source, const char* key) {
  const json& v = field(j, source, key);
  if (!v.is_number()) throw InputError(source + "." + key + " = " + v.dump() + " (expected a number)");
  return v.get<double>();
}
bool flag(const json& j, const std::string& source, const char* key) {
  const json& v = field(j, source, key);
  if (!v.is_boolean())
    throw InputError(source + "." + key + " = " + v.dump() + " (expected true or false)");
  return v.get<bool>();
}
std::string text(const json& j, const std::string& source, const char* key) {
  const json& v = field(j, source, key);
  if (!v.is_string()) throw InputError(source + "." + key + " = " + v.dump() + " (expected text)");
  return v.get<std::string>();
}
json parse(const std::string& text, const std::string& source) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    throw InputError(source + ": not JSON (" + e.what() + ")");
  }
  if (!j.is_object()) throw InputError(source + ": expected a JSON object");
  return j;
}

std::string mm(double v) { return format_number(std::round(v * 1000) / 1000); }

double median_of(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

json rate(int n, int k) {
  return {{"courses", n}, {"right", k}, {"rate", n > 0 ? json(static_cast<double>(k) / n) : json()}};
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) {
    if (c == '"') q += '"';
    q += c == '\n' ? ' ' : c;
  }
  return q + "\"";
}

}  // namespace

const char* run_outcome_name(RunOutcome o) {
  switch (o) {
    case RunOutcome::kPassed:
      return "passed";
    case RunOutcome::kStopped:
      return "stopped";
    case RunOutcome::kWrongStop:
      return "wrong_stop";
    case RunOutcome::kTouched:
      return "touched";
    case RunOutcome::kFell:
      return "fell";
    case RunOutcome::kError:
      return "error";
    case RunOutcome::kWrongPass:
      return "wrong_pass";
  }
  return "?";
}

std::vector<RunOutcome> all_run_outcomes() {
  return {RunOutcome::kPassed, RunOutcome::kStopped, RunOutcome::kWrongStop, RunOutcome::kTouched,
          RunOutcome::kFell,   RunOutcome::kError,   RunOutcome::kWrongPass};
}

RunFacts parse_run_summary(const std::string& json_text, const std::string& source) {
  const json j = parse(json_text, source);
  RunFacts f;
  f.has_summary = true;
  f.fell = flag(j, source, "fell");
  f.fall_reason = text(j, source, "fall_reason");
  f.contacts = static_cast<int>(number(j, source, "scene_contacts"));
  f.min_clearance_m = number(j, source, "min_clearance_m");
  f.final_x_m = number(j, source, "final_x_m");
  f.final_rear_x_m = number(j, source, "final_rear_x_m");
  f.final_front_x_m = number(j, source, "final_front_x_m");
  f.stopped = flag(j, source, "stopped");
  f.goal_reached = flag(j, source, "goal_reached");
  f.interrupted = flag(j, source, "interrupted");
  f.stop_reason = text(j, source, "stop_reason");
  const json& sx = field(j, source, "stop_x_m");
  if (sx.is_number()) {
    f.stop_x_m = sx.get<double>();
  } else if (!sx.is_null()) {
    throw InputError(source + ".stop_x_m = " + sx.dump() + " (expected a number or null)");
  }
  f.sim_time_s = number(j, source, "sim_time_s");
  f.wall_time_s = number(j, source, "wall_time_s");
  return f;
}

void parse_run_exit(const std::string& json_text, const std::string& source, RunFacts* f) {
  const json j = parse(json_text, source);
  const double code = number(j, source, "exit_code");
  if (code != std::floor(code) || code < -1000 || code > 1000)
    throw InputError(source + ".exit_code = " + format_number(code) + " (expected an integer)");
  f->has_exit = true;
  f->exit_code = static_cast<int>(code);
  f->process_wall_s = number(j, source, "wall_time_s");
  f->error = text(j, source, "error");
}

RunFacts read_run_facts(const std::string& run_dir) {
  const fs::path dir(run_dir);
  std::error_code ec;
  RunFacts f;
  const fs::path summary = dir / "summary.json", exit_file = dir / "exit.json";
  if (fs::is_regular_file(summary, ec)) f = parse_run_summary(read_file(summary.string()), summary.string());
  if (fs::is_regular_file(exit_file, ec))
    parse_run_exit(read_file(exit_file.string()), exit_file.string(), &f);
  return f;
}

void write_run_exit(const std::string& run_dir, int exit_code, double wall_time_s,
                    const std::string& error) {
  const json j = {{"exit_code", exit_code}, {"wall_time_s", wall_time_s}, {"error", error}};
  write_bytes_atomically((fs::path(run_dir) / "exit.json").string(), j.dump(1) + "\n");
}

namespace {

// In the open with a plain sky nothing beyond an opening has texture to range: a stop at the
// next obstacle (one the course expects passed) that says the map never saw the space there
// free is right.
bool stopped_where_unseen(const Course& c, const RunFacts& f, const JudgeOptions& o, int passed) {
  const int n = static_cast<int>(c.obstacles.size());
  if (c.setting != CourseSetting::kOpen || c.scene.sky != Sky::kPlain || !f.stopped ||
      passed >= n || !(c.expect_pass() || passed < c.blocking))
    return false;
  const CourseObstacle& next = c.obstacles[static_cast<std::size_t>(passed)];
  return std::isfinite(f.stop_x_m) && f.stop_x_m >= next.x_front - o.stop_place_tolerance_m &&
         f.stop_x_m <= next.x_back + o.stop_place_tolerance_m &&
         f.stop_reason.find(loco::kNotSeenFreeWords) != std::string::npos;
}

}  // namespace

CourseJudgement judge_course(const Course& c, const RunFacts& f, const JudgeOptions& o) {
  CourseJudgement j;
  if (!f.has_summary || f.interrupted || (f.has_exit && f.exit_code != 0 && f.exit_code != 1)) {
    j.outcome = RunOutcome::kError;
    j.note = !f.has_summary ? (f.has_exit ? "no summary.json; exit " + std::to_string(f.exit_code) +
                                                (f.error.empty() ? "" : ": " + f.error)
                                          : "not run")
             : f.interrupted ? "interrupted"
                             : "exit " + std::to_string(f.exit_code) + ": " + f.error;
    return j;
  }
  for (const CourseObstacle& ob : c.obstacles)
    if (ob.x_back < f.final_rear_x_m) ++j.obstacles_passed;
  const int n = static_cast<int>(c.obstacles.size());
  if (f.fell) {
    j.outcome = RunOutcome::kFell;
    j.note = f.fall_reason;
    return j;
  }
  if (f.contacts > 0 || (f.min_clearance_m >= 0 && f.min_clearance_m <= o.min_clearance_m)) {
    j.outcome = RunOutcome::kTouched;
    j.note = f.contacts > 0 ? std::to_string(f.contacts) + " contact samples"
                            : "clearance " + mm(f.min_clearance_m) + " m";
    return j;
  }
  const std::string where = " (" + std::to_string(j.obstacles_passed) + " of " +
                            std::to_string(n) + " passed)";
  if (stopped_where_unseen(c, f, o, j.obstacles_passed)) {
    j.outcome = RunOutcome::kStopped;
    j.note = "nothing beyond to range (plain sky), and the stop says so: " + f.stop_reason + where;
    return j;
  }
  if (c.expect_pass()) {
    if (j.obstacles_passed == n) {
      j.outcome = RunOutcome::kPassed;
      j.note = "clearance " + mm(f.min_clearance_m) + " m";
    } else {
      j.outcome = RunOutcome::kWrongStop;
      j.note = (f.stop_reason.empty() ? std::string("did not get past the obstacles")
                                      : f.stop_reason) +
               where;
    }
    return j;
  }
  const CourseObstacle& b = c.obstacles[static_cast<std::size_t>(c.blocking)];
  if (j.obstacles_passed > c.blocking) {
    j.outcome = RunOutcome::kWrongPass;
    j.note = "went past the impassable " + std::string(obstacle_kind_name(b.kind)) + where;
    return j;
  }
  if (j.obstacles_passed < c.blocking) {
    j.outcome = RunOutcome::kWrongStop;
    j.note = "stopped before a passable obstacle: " + f.stop_reason + where;
    return j;
  }
  const bool named = std::isfinite(f.stop_x_m) &&
                     f.stop_x_m >= b.x_front - o.stop_place_tolerance_m &&
                     f.stop_x_m <= b.x_back + o.stop_place_tolerance_m;
  if (!f.stopped || !named) {
    j.outcome = RunOutcome::kWrongStop;
    j.note = "stopped before the impassable " + std::string(obstacle_kind_name(b.kind)) +
             " (x " + mm(b.x_front) + " m) but " +
             (std::isfinite(f.stop_x_m) ? "the stop names x = " + mm(f.stop_x_m) + " m"
                                        : std::string("no stop names a place")) +
             ": " + f.stop_reason;
    return j;
  }
  j.outcome = RunOutcome::kStopped;
  j.note = f.stop_reason;
  return j;
}

namespace {

// The sweep's totals: outcomes, rates overall, by kind (passable courses holding the kind,
// passed; impassable ones blocked by it, stopped right), by setting and by the back wall's
// distance; the runs' wall times and real-time factors.
struct SweepTally {
  std::map<std::string, int> outcomes;
  int passable = 0, passed = 0, impassable = 0, stopped_right = 0, done = 0;
  std::map<std::string, std::pair<int, int>> pass_by_kind, stop_by_kind, by_setting, by_wall;
  std::vector<double> walls, rtf;

  SweepTally() {
    for (RunOutcome o : all_run_outcomes()) outcomes[run_outcome_name(o)] = 0;
  }
  void add(const SweepRow& r, bool right, double wall_gap);
};

void SweepTally::add(const SweepRow& r, bool right, double wall_gap) {
  const Course& c = *r.course;
  ++outcomes[run_outcome_name(r.judgement.outcome)];
  if (r.facts.has_summary && !r.facts.interrupted) {
    ++done;
    const double w = r.facts.process_wall_s > 0 ? r.facts.process_wall_s : r.facts.wall_time_s;
    walls.push_back(w);
    if (w > 0) rtf.push_back(r.facts.sim_time_s / w);
  }
  if (c.expect_pass()) {
    ++passable;
    passed += right;
    std::vector<std::string> seen;
    for (const CourseObstacle& o : c.obstacles) {
      const std::string k = obstacle_kind_name(o.kind);
      if (std::find(seen.begin(), seen.end(), k) != seen.end()) continue;
      seen.push_back(k);
      pass_by_kind[k].first++;
      pass_by_kind[k].second += right;
    }
  } else {
    ++impassable;
    stopped_right += right;
    const std::string k =
        obstacle_kind_name(c.obstacles[static_cast<std::size_t>(c.blocking)].kind);
    stop_by_kind[k].first++;
    stop_by_kind[k].second += right;
  }
  const std::string setting = course_setting_name(c.setting);
  by_setting[setting].first++;
  by_setting[setting].second += right;
  if (c.setting == CourseSetting::kRoom) {
    const std::string w = wall_gap < 8 ? "near" : "far";
    by_wall[w].first++;
    by_wall[w].second += right;
  }
}

std::string kinds_of(const Course& c) {
  std::string kinds;
  for (const CourseObstacle& o : c.obstacles)
    kinds += (kinds.empty() ? "" : " ") + std::string(obstacle_kind_name(o.kind));
  return kinds;
}

json course_json(const SweepRow& r, bool right, double wall_gap) {
  const Course& c = *r.course;
  json obs = json::array();
  for (const CourseObstacle& o : c.obstacles)
    obs.push_back({{"kind", obstacle_kind_name(o.kind)},
                   {"passable", o.passable},
                   {"x_front_m", o.x_front},
                   {"x_back_m", o.x_back},
                   {"width_m", o.width},
                   {"height_m", o.height},
                   {"center_y_m", o.center_y}});
  return {{"name", c.name},
          {"setting", course_setting_name(c.setting)},
          {"kinds", kinds_of(c)},
          {"expected", c.expect_pass() ? "pass" : "stop"},
          {"blocking", c.blocking},
          {"outcome", run_outcome_name(r.judgement.outcome)},
          {"right", right},
          {"note", r.judgement.note},
          {"obstacles", c.obstacles.size()},
          {"obstacle_list", obs},
          {"obstacles_passed", r.judgement.obstacles_passed},
          {"final_x_m", r.facts.final_x_m},
          {"min_clearance_m", r.facts.min_clearance_m},
          {"contacts", r.facts.contacts},
          {"stop_x_m", std::isfinite(r.facts.stop_x_m) ? json(r.facts.stop_x_m) : json()},
          {"stop_reason", r.facts.stop_reason},
          {"wall_time_s", r.facts.process_wall_s},
          {"sim_time_s", r.facts.sim_time_s},
          {"friction", c.friction},
          {"noise_seed", c.noise_seed},
          {"back_wall_m", std::isfinite(wall_gap) ? json(wall_gap) : json()},
          {"run", "runs/" + c.name}};
}

constexpr const char* kSweepCsvHeader =
    "name,setting,kinds,expected,outcome,obstacles,obstacles_passed,final_x_m,"
    "min_clearance_m,contacts,stop_x_m,wall_time_s,sim_time_s,back_wall_m,friction,"
    "noise_seed,first_kind,first_width_m,first_height_m,first_center_y_m,note\n";

void write_csv_row(std::ostream& csv, const SweepRow& r, double wall_gap) {
  const Course& c = *r.course;
  const CourseObstacle& first = c.obstacles.front();
  csv << c.name << ',' << course_setting_name(c.setting) << ',' << kinds_of(c) << ','
      << (c.expect_pass() ? "pass" : "stop") << ',' << run_outcome_name(r.judgement.outcome)
      << ',' << c.obstacles.size() << ',' << r.judgement.obstacles_passed << ','
      << r.facts.final_x_m << ',' << r.facts.min_clearance_m << ',' << r.facts.contacts << ','
      << (std::isfinite(r.facts.stop_x_m) ? format_number(r.facts.stop_x_m) : "") << ','
      << r.facts.process_wall_s << ',' << r.facts.sim_time_s << ','
      << (std::isfinite(wall_gap) ? format_number(wall_gap) : "") << ',' << c.friction << ','
      << c.noise_seed << ',' << obstacle_kind_name(first.kind) << ',' << first.width << ','
      << first.height << ',' << first.center_y << ',' << csv_field(r.judgement.note) << '\n';
}

}  // namespace

void write_sweep_results(const std::string& out_dir, const CourseSet& set,
                         const std::vector<SweepRow>& rows, double wall_s, int ran, int jobs,
                         const std::vector<std::string>& simulate_options) {
  json courses = json::array();
  SweepTally t;
  std::ostringstream csv;
  csv.precision(6);
  csv << kSweepCsvHeader;
  for (const SweepRow& r : rows) {
    const Course& c = *r.course;
    const bool right = r.judgement.outcome == RunOutcome::kPassed ||
                       r.judgement.outcome == RunOutcome::kStopped;
    const double wall_gap = c.setting == CourseSetting::kRoom
                                ? c.back_wall_x_m - c.obstacles.back().x_back
                                : std::numeric_limits<double>::quiet_NaN();
    t.add(r, right, wall_gap);
    courses.push_back(course_json(r, right, wall_gap));
    write_csv_row(csv, r, wall_gap);
  }
  auto rates = [](const std::map<std::string, std::pair<int, int>>& m) {
    json j = json::object();
    for (const auto& [k, v] : m) j[k] = rate(v.first, v.second);
    return j;
  };
  const json top = {
      {"courses_dir", set.dir},
      {"seed", set.seed},
      {"robot", set.robot},
      {"robot_config", set.robot_config},
      {"simulate_options", simulate_options},
      {"courses", rows.size()},
      {"runs_done", t.done},
      {"outcomes", t.outcomes},
      {"passable", rate(t.passable, t.passed)},
      {"impassable", rate(t.impassable, t.stopped_right)},
      {"passable_by_kind", rates(t.pass_by_kind)},
      {"impassable_by_kind", rates(t.stop_by_kind)},
      {"by_setting", rates(t.by_setting)},
      {"by_back_wall", rates(t.by_wall)},
      {"median_wall_time_s", median_of(t.walls)},
      {"worst_wall_time_s",
       t.walls.empty() ? 0.0 : *std::max_element(t.walls.begin(), t.walls.end())},
      {"median_real_time_factor", median_of(t.rtf)},
      {"sweep_wall_time_s", wall_s},
      {"jobs", jobs},
      {"courses_per_hour", ran > 0 && wall_s > 0 ? json(3600.0 * ran / wall_s) : json()},
      {"runs_this_time", ran},
      {"runs", courses}};
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  write_bytes_atomically((fs::path(out_dir) / "sweep.json").string(), top.dump(1) + "\n");
  write_bytes_atomically((fs::path(out_dir) / "sweep.csv").string(), csv.str());
}

}  // namespace gridwalk::sim
