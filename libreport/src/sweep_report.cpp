#include "gridwalk/report/sweep_report.hpp"

#include <array>
#include <cmath>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "gridwalk/core/atomic_file.hpp"
#include "gridwalk/core/error.hpp"
#include "gridwalk/report/gnuplot.hpp"

namespace gridwalk::report {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string esc(const std::string& s) {
  std::string out;
  for (const char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string fixed(double v, int digits) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(digits);
  s << v;
  return s.str();
}

std::string pct(const json& rate) {
  if (!rate.is_object() || !rate.contains("rate") || !rate["rate"].is_number()) return "-";
  return fixed(100 * rate["rate"].get<double>(), 1) + " % (" +
         std::to_string(rate["right"].get<int>()) + " of " +
         std::to_string(rate["courses"].get<int>()) + ")";
}

// What became of one obstacle of a run: passed, the robot stopped right before it, it failed
// there (a wrong stop, a touch, a fall, at the first one not passed), or it was not reached.
enum Fate { kPassedIt = 0, kStoppedRight = 1, kFailedHere = 2, kTouchedRun = 3, kNotReached = 4 };
const char* kFateTitle[] = {"passed", "stopped before it, rightly", "failed here",
                            "passed, but the run touched", "not reached"};
const char* kFateColour[] = {"#2a9d3c", "#285ad2", "#d7322a", "#f08c00", "#a0a0a0"};

int fate(const json& run, std::size_t index) {
  const int passed = run.value("obstacles_passed", 0);
  const std::string outcome = run.value("outcome", "error");
  const int i = static_cast<int>(index);
  if (outcome == "touched" || outcome == "fell") return i <= passed ? kTouchedRun : kNotReached;
  if (i < passed) return kPassedIt;
  if (i > passed) return kNotReached;
  return outcome == "stopped" ? kStoppedRight : kFailedHere;
}

struct Scatter {
  std::string stem, title, caption, xlabel, ylabel;
  std::vector<std::array<double, 3>> points;  // x, y, fate
};

void draw(const Scatter& s, const std::string& dir) {
  const std::string data = (fs::path(dir) / "data").string();
  std::error_code ec;
  fs::create_directories(data, ec);
  std::ostringstream rows;
  rows.precision(6);
  for (const auto& p : s.points) rows << p[0] << ' ' << p[1] << ' ' << p[2] << '\n';
  write_bytes_atomically((fs::path(data) / (s.stem + ".dat")).string(), rows.str());
  std::ostringstream gp;
  gp << "set title " << quoted(s.title) << "\nset xlabel " << quoted(s.xlabel)
     << "\nset ylabel " << quoted(s.ylabel) << "\nset grid\nset key outside bottom center horizontal\n"
     << "set offsets graph 0.05, graph 0.05, graph 0.08, graph 0.08\nplot ";
  for (int f = 0; f < 5; ++f) {
    gp << (f ? ", " : "") << "'data/" << s.stem << ".dat' using 1:($3 == " << f
       << " ? $2 : NaN) with points pt 7 ps 1.4 lc rgb '" << kFateColour[f] << "' title "
       << quoted(kFateTitle[f]);
  }
  gp << "\n";
  plot(gp.str(), (fs::path(dir) / s.stem).string(), 1000, 640, dir);
}

}  // namespace

namespace {
SweepReport write_report(const std::string& out_dir);
}  // namespace

SweepReport write_sweep_report(const std::string& out_dir) {
  try {
    return write_report(out_dir);
  } catch (const json::exception& e) {  // a field of the wrong type
    throw InputError((fs::path(out_dir) / "sweep.json").string() +
                     ": not what gridwalk sweep writes (" + e.what() + ")");
  }
}

namespace {
SweepReport write_report(const std::string& out_dir) {
  const fs::path out(out_dir), dir = out / "report";
  const std::string path = (out / "sweep.json").string();
  json j;
  try {
    j = json::parse(read_file(path));
  } catch (const json::exception& e) {
    throw InputError(path + ": not JSON (" + e.what() + ")");
  }
  if (!j.is_object() || !j.contains("runs") || !j["runs"].is_array())
    throw InputError(path + ": not a gridwalk sweep's sweep.json (no runs)");
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (!fs::is_directory(dir, ec)) throw InputError(dir.string() + ": cannot create the folder");
  SweepReport r;

  // The figures: each obstacle of each run, its parameters and what became of it.
  Scatter board{"openings", "Boards: the opening's place and width",
                "Every opening a robot could pass (boards, and the larger of two), by its "
                "centre across the path and its width; colour: what became of it.",
                "opening centre, y [m]", "opening width [m]", {}};
  Scatter board_h{"opening_heights", "Boards: the opening's width and height",
                  "The same openings by width and height.", "opening width [m]",
                  "opening height [m]", {}};
  Scatter others{"others", "Beams, corridors and blocks",
                 "Beams by their bottom's height (x 0 to 1 m: the bottom less 1 m, so they "
                 "sit apart), corridors by width (x 1 to 2: width + 1 m), blocks by the room "
                 "beside them (x 2 to 3: room + 1.5 m); y: the obstacle's place along the path.",
                 "beam bottom - 1 m | corridor width + 1 m | block room + 1.5 m",
                 "obstacle's front x [m]", {}};
  Scatter wall{"back_wall", "Outcome and the back wall",
               "Each course's last obstacle by the distance from it to the back wall (open "
               "courses at 0) and the robot's final x past it.",
               "back wall behind the last obstacle [m] (0: open)",
               "final x - last obstacle's back [m]", {}};
  for (const json& run : j["runs"]) {
    const json obs = run.value("obstacle_list", json::array());
    for (std::size_t i = 0; i < obs.size(); ++i) {
      const json& o = obs[i];
      const double f = fate(run, i);
      const std::string kind = o.value("kind", "");
      const double w = o.value("width_m", 0.0), h = o.value("height_m", 0.0);
      if ((kind == "board" || kind == "two_openings")) {
        board.points.push_back({o.value("center_y_m", 0.0), w, f});
        board_h.points.push_back({w, h, f});
      } else if (kind == "beam") {
        others.points.push_back({h - 1.0, o.value("x_front_m", 0.0), f});
      } else if (kind == "corridor") {
        others.points.push_back({w + 1.0, o.value("x_front_m", 0.0), f});
      } else if (kind == "block") {
        others.points.push_back({w + 1.5, o.value("x_front_m", 0.0), f});
      }
    }
    if (!obs.empty()) {
      const double gap = run.contains("back_wall_m") && run["back_wall_m"].is_number()
                             ? run["back_wall_m"].get<double>()
                             : 0.0;
      wall.points.push_back({gap, run.value("final_x_m", 0.0) - obs.back().value("x_back_m", 0.0),
                             static_cast<double>(fate(run, obs.size() - 1))});
    }
  }
  std::vector<const Scatter*> made;
  for (const Scatter* s : {&board, &board_h, &others, &wall}) {
    if (s->points.empty()) continue;
    try {
      draw(*s, dir.string());
      r.figures.push_back(s->stem);
      made.push_back(s);
    } catch (const std::exception& e) {
      r.failures.push_back(s->stem + ": " + e.what());
    }
  }

  const json by_setting = j.value("by_setting", json::object()),
             by_wall = j.value("by_back_wall", json::object()),
             pass_kind = j.value("passable_by_kind", json::object()),
             stop_kind = j.value("impassable_by_kind", json::object()),
             outcomes = j.value("outcomes", json::object()),
             options = j.value("simulate_options", json::array());
  std::ostringstream h;
  h << "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n"
    << "<title>gridwalk sweep: " << esc(out_dir) << "</title>\n<style>"
    << "body { font-family: 'DejaVu Sans', Arial, sans-serif; margin: 24px; color: #222; "
       "max-width: 1500px; }\ntable { border-collapse: collapse; margin: 8px 0 16px; }\n"
       "th, td { border: 1px solid #ccc; padding: 3px 8px; text-align: left; font-size: 13px; }\n"
       "th { background: #f2f2f2; } .right { color: #2a7a3a; } .wrong { color: #b00; }\n"
       "figure img { max-width: 100%; border: 1px solid #ddd; }\n"
    << "</style></head>\n<body>\n<h1>gridwalk sweep</h1>\n<p>Courses: <code>"
    << esc(j.value("courses_dir", "")) << "</code> (seed " << j.value("seed", 0) << "), "
    << j.value("courses", 0) << " courses, " << j.value("runs_done", 0)
    << " run. Options for every run: <code>";
  for (const json& s : options)
    h << esc(s.get<std::string>()) << " ";
  h << "</code></p>\n<h2>Rates</h2>\n<table>\n<tr><th>passable courses passed</th><td>"
    << pct(j["passable"]) << "</td></tr>\n<tr><th>impassable courses stopped right</th><td>"
    << pct(j["impassable"]) << "</td></tr>\n";
  for (const auto& [k, v] : by_setting.items())
    h << "<tr><th>right, " << esc(k) << "</th><td>" << pct(v) << "</td></tr>\n";
  for (const auto& [k, v] : by_wall.items())
    h << "<tr><th>right, back wall " << esc(k) << "</th><td>" << pct(v) << "</td></tr>\n";
  h << "<tr><th>median wall time a course</th><td>"
    << fixed(j.value("median_wall_time_s", 0.0), 1) << " s (worst "
    << fixed(j.value("worst_wall_time_s", 0.0), 1) << " s), real-time factor "
    << fixed(j.value("median_real_time_factor", 0.0), 2) << "</td></tr>\n"
    << "<tr><th>throughput</th><td>"
    << (j.contains("courses_per_hour") && j["courses_per_hour"].is_number()
            ? fixed(j["courses_per_hour"].get<double>(), 0) + " courses an hour with " +
                  std::to_string(j.value("jobs", 0)) + " jobs"
            : std::string("-"))
    << "</td></tr>\n</table>\n";
  h << "<h2>By obstacle kind</h2>\n<table><tr><th>kind</th><th>passable courses with it, "
       "passed</th><th>impassable courses it blocks, stopped right</th></tr>\n";
  std::map<std::string, std::pair<std::string, std::string>> kinds;
  for (const auto& [k, v] : pass_kind.items())
    kinds[k].first = pct(v);
  for (const auto& [k, v] : stop_kind.items())
    kinds[k].second = pct(v);
  for (const auto& [k, v] : kinds)
    h << "<tr><td>" << esc(k) << "</td><td>" << (v.first.empty() ? "-" : v.first) << "</td><td>"
      << (v.second.empty() ? "-" : v.second) << "</td></tr>\n";
  h << "</table>\n<h2>Outcomes</h2>\n<table><tr>";
 for (const auto& [k, v] : outcomes.items())
    h << "<th>" << esc(k) << "</th>";
  h << "</tr><tr>";
 for (const auto& [k, v] : outcomes.items()) h << "<td>" << v << "</td>";
  h << "</tr></table>\n";
  if (!r.failures.empty()) {
    h << "<h2>Not made</h2>\n<ul>\n";
    for (const std::string& f : r.failures) h << "<li class=\"wrong\">" << esc(f) << "</li>\n";
    h << "</ul>\n";
  }
  h << "<h2>Figures</h2>\n";
  for (const Scatter* s : made)
    h << "<figure><a href=\"" << s->stem << ".svg\"><img src=\"" << s->stem << ".png\" alt=\""
      << esc(s->title) << "\"></a><figcaption><b>" << esc(s->title) << ".</b> " << esc(s->caption)
      << "</figcaption></figure>\n";
  h << "<h2>Courses</h2>\n<table>\n<tr><th>course</th><th>setting</th><th>obstacles</th>"
       "<th>expected</th><th>outcome</th><th>passed</th><th>final x [m]</th>"
       "<th>clearance [m]</th><th>wall [s]</th><th>why</th></tr>\n";
  for (const json& run : j["runs"]) {
    const std::string name = run.value("name", "");
    const fs::path run_report = out / "runs" / name / "report" / "index.html";
    const std::string link = fs::is_regular_file(run_report, ec)
                                 ? "<a href=\"../runs/" + esc(name) + "/report/index.html\">" +
                                       esc(name) + "</a>"
                                 : esc(name);
    const bool right = run.value("right", false);
    h << "<tr><td>" << link << "</td><td>" << esc(run.value("setting", "")) << "</td><td>"
      << esc(run.value("kinds", "")) << "</td><td>" << esc(run.value("expected", ""))
      << "</td><td class=\"" << (right ? "right" : "wrong") << "\">"
      << esc(run.value("outcome", "")) << "</td><td>" << run.value("obstacles_passed", 0) << " / "
      << run.value("obstacles", 0) << "</td><td>" << fixed(run.value("final_x_m", 0.0), 2)
      << "</td><td>" << fixed(run.value("min_clearance_m", 0.0), 3) << "</td><td>"
      << fixed(run.value("wall_time_s", 0.0), 1) << "</td><td>" << esc(run.value("note", ""))
      << "</td></tr>\n";
  }
  h << "</table>\n</body></html>\n";
  r.index_html = (dir / "index.html").string();
  write_bytes_atomically(r.index_html, h.str());
  return r;
}
}  // namespace

}  // namespace gridwalk::report
