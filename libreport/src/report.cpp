#include "gridwalk/report/report.hpp"

#include <cmath>
#include <filesystem>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <sstream>

#include "gridwalk/core/atomic_file.hpp"
#include "gridwalk/core/error.hpp"
#include "gridwalk/map/grid_map.hpp"
#include "gridwalk/report/table.hpp"
#include "gridwalk/sim/scene.hpp"

namespace gridwalk::report {
namespace fs = std::filesystem;
namespace {

std::string html_escape(const std::string& s) {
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

// JSON inside <script>: no "</" may end the element early.
std::string script_safe(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '<' && i + 1 < s.size() && s[i + 1] == '/') {
      out += "<\\/";
      ++i;
    } else {
      out += s[i];
    }
  }
  return out;
}

double rounded(double v, double unit) { return std::round(v / unit) * unit; }

std::string fixed(double v, int digits) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << v;
  return s.str();
}

// The run's data for the 3D view.
nlohmann::json view_data(const std::string& run, ReportResult* r) {
  nlohmann::json d;
  // The final map's occupied cells.
  const std::unique_ptr<map::GridMap> m = map::load_grid_map((fs::path(run) / "map.gwm").string());
  const map::GridSpec g = m->bounds();
  nlohmann::json cells = nlohmann::json::array();
  m->for_each_occupied([&](const Eigen::Vector3d& c) {
    cells.push_back(rounded(c.x(), 1e-3));
    cells.push_back(rounded(c.y(), 1e-3));
    cells.push_back(rounded(c.z(), 1e-3));
  });
  r->map_cells = static_cast<int>(cells.size() / 3);
  const Eigen::Vector3d lo = g.min_corner(), hi = g.max_corner();
  d["map"] = {{"resolution", g.resolution},
              {"min", {lo.x(), lo.y(), lo.z()}},
              {"max", {hi.x(), hi.y(), hi.z()}},
              {"cells", std::move(cells)}};
  // The scene's solids.
  const sim::Scene scene = sim::load_scene((fs::path(run) / "scene.yaml").string());
  nlohmann::json solids = nlohmann::json::array();
  for (const sim::Box& b : scene.solids())
    solids.push_back(
        {{"min", {b.min.x(), b.min.y(), b.min.z()}}, {"max", {b.max.x(), b.max.y(), b.max.z()}}});
  d["solids"] = std::move(solids);
  // The root's path every 0.1 s.
  const Table trace = Table::read((fs::path(run) / "trace.csv").string());
  nlohmann::json path = nlohmann::json::array();
  const auto &t = trace.column("t"), &bx = trace.column("base_x"), &by = trace.column("base_y"),
             &bz = trace.column("base_z");
  for (std::size_t i = 0; i < trace.rows(); i += 20)
    path.push_back(
        {rounded(t[i], 1e-3), rounded(bx[i], 1e-4), rounded(by[i], 1e-4), rounded(bz[i], 1e-4)});
  d["path"] = std::move(path);
  // The footsteps.
  const Table feet = Table::read((fs::path(run) / "footsteps.csv").string());
  nlohmann::json steps = nlohmann::json::array();
  for (std::size_t i = 0; i < feet.rows(); ++i) {
    const double x0 = feet.column("sole_x_min_m")[i], x1 = feet.column("sole_x_max_m")[i];
    const double y0 = feet.column("sole_y_min_m")[i], y1 = feet.column("sole_y_max_m")[i];
    const double yaw = feet.column("yaw_rad")[i];
    const double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1);
    steps.push_back(
        {{"foot", feet.column("left")[i] > 0.5 ? "left" : "right"},
         {"x", rounded(feet.column("x_m")[i] + std::cos(yaw) * cx - std::sin(yaw) * cy, 1e-4)},
         {"y", rounded(feet.column("y_m")[i] + std::sin(yaw) * cx + std::cos(yaw) * cy, 1e-4)},
         {"yaw", rounded(yaw, 1e-4)},
         {"length", x1 - x0},
         {"width", y1 - y0}});
  }
  d["footsteps"] = std::move(steps);
  // The postures.
  const std::string posture_path = (fs::path(run) / "postures.json").string();
  nlohmann::json postures;
  try {
    postures = nlohmann::json::parse(read_file(posture_path));
  } catch (const nlohmann::json::exception& e) {
    throw InputError(posture_path + ": not valid JSON (" + e.what() + ")");
  }
  if (!postures.contains("times") || !postures.contains("poses") || !postures.contains("links"))
    throw InputError(posture_path + ": needs times, poses and links");
  postures.erase("pose_format");
  r->postures = static_cast<int>(postures["times"].size());
  d["postures"] = std::move(postures);
  // The first view: behind and to the left of the start, looking along the path.
  const double x_mid = 0.5 * (lo.x() + hi.x());
  d["view"] = {{"eye", {-2.5, -4.5, 4.0}}, {"target", {x_mid * 0.6, 0.0, 0.5}}};
  return d;
}

std::string row(const std::string& name, const std::string& value) {
  return "<tr><th>" + html_escape(name) + "</th><td>" + html_escape(value) + "</td></tr>\n";
}

std::string summary_table(const nlohmann::json& s) {
  auto get = [&](const char* k, double fallback = std::nan("")) {
    return s.contains(k) && s[k].is_number() ? s[k].get<double>() : fallback;
  };
  auto text = [&](const char* k) {
    return s.contains(k) && s[k].is_string() ? s[k].get<std::string>() : std::string();
  };
  auto flag = [&](const char* k) { return s.contains(k) && s[k].is_boolean() && s[k].get<bool>(); };
  std::string h = "<table class=\"summary\">\n";
  h += row("scene", text("scene"));
  h += row("gates passed",
           fixed(get("gates_passed", 0), 0) + " of " + fixed(get("gates_total", 0), 0));
  h += row("goal", std::string(flag("goal_reached") ? "reached" : "not reached") + " (goal x " +
                       fixed(get("goal_x_m"), 2) + " m, final x " + fixed(get("final_x_m"), 2) +
                       " m)");
  h += row("fall", flag("fell") ? "fell: " + text("fall_reason") : "no fall");
  if (flag("stopped")) h += row("stopped", text("stop_reason"));
  if (flag("interrupted")) h += row("interrupted", "yes (Ctrl-C): the run is incomplete");
  h += row("smallest clearance", fixed(get("min_clearance_m"), 3) + " m (" +
                                     text("min_clearance_link") +
                                     " at t = " + fixed(get("min_clearance_t_s"), 2) + " s)");
  h += row("scene contacts", fixed(get("scene_contacts", 0), 0));
  h += row("largest trunk tilt", fixed(get("max_trunk_tilt_deg"), 2) + " deg");
  h += row("largest slip", fixed(1000 * get("max_slip_m"), 1) + " mm");
  h += row("stereo frames mapped", fixed(get("frames", 0), 0));
  h += row("simulated / wall time", fixed(get("sim_time_s"), 1) + " s / " +
                                        fixed(get("wall_time_s"), 1) + " s (real-time factor " +
                                        fixed(get("real_time_factor"), 2) + ")");
  h += "</table>\n";
  if (s.contains("stage_wall_s") && s["stage_wall_s"].is_object()) {
    h += "<table class=\"stages\"><tr><th>stage</th><th>wall [s]</th><th>share</th></tr>\n";
    for (const auto& [k, v] : s["stage_wall_s"].items()) {
      const double share = s.contains("stage_share") && s["stage_share"].contains(k)
                               ? s["stage_share"][k].get<double>()
                               : std::nan("");
      h += "<tr><td>" + html_escape(k) + "</td><td>" + fixed(v.get<double>(), 2) + "</td><td>" +
           fixed(100 * share, 1) + " %</td></tr>\n";
    }
    h += "</table>\n";
  }
  return h;
}

const char* kStyle = R"(
body { font-family: 'DejaVu Sans', Arial, sans-serif; margin: 24px; color: #222; max-width: 1500px; }
h1 { font-size: 22px; } h2 { font-size: 18px; margin-top: 28px; }
table { border-collapse: collapse; margin: 8px 0 16px; }
th, td { border: 1px solid #ccc; padding: 4px 10px; text-align: left; font-size: 14px; }
th { background: #f2f2f2; }
figure { margin: 16px 0; } figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption { font-size: 14px; color: #444; margin-top: 4px; }
#view3d { width: 100%; height: 560px; border: 1px solid #ccc; }
#time-slider { width: 60%; } .failure { color: #b00; }
)";

}  // namespace

ReportResult write_gate_report(const std::string& run) {
  const std::string summary_path = (fs::path(run) / "summary.json").string();
  if (!fs::is_regular_file(summary_path))
    throw InputError(run + ": not a gate simulation's run folder (no summary.json)");
  nlohmann::json summary;
  try {
    summary = nlohmann::json::parse(read_file(summary_path));
  } catch (const nlohmann::json::exception& e) {
    throw InputError(summary_path + ": not valid JSON (" + e.what() + ")");
  }
  const std::string dir = (fs::path(run) / "report").string();
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (!fs::is_directory(dir, ec)) throw InputError(dir + ": cannot create the folder");
  ReportResult r;
  auto attempt = [&](const char* what, const auto& make) {
    try {
      r.figures.push_back(make());
    } catch (const std::exception& e) {
      r.failures.push_back(std::string(what) + ": " + e.what());
    }
  };
  attempt("Fig. 13", [&] { return plot_fig13(run, dir); });
  attempt("Fig. 13 from above", [&] { return plot_fig13_top(run, dir); });
  if (fs::exists(fs::path(run) / "paths.csv"))  // (run folders from before it was written)
    attempt("paths", [&] { return plot_paths(run, dir); });
  attempt("ZMP and CoM", [&] { return plot_zmp_com(run, dir); });
  attempt("attitude", [&] { return plot_attitude(run, dir); });
  attempt("snapshots", [&] { return plot_snapshots(run, dir, 8); });
  std::unique_ptr<map::GridMap> map;
  try {
    map = map::load_grid_map((fs::path(run) / "map.gwm").string());
  } catch (const std::exception& e) {
    r.failures.push_back(std::string("map: ") + e.what());
  }
  if (map) {
    attempt("map cells", [&] { return plot_map_cells(*map, dir, "map_cells"); });
    attempt("map slices", [&] { return plot_map_slices(*map, dir, "map_slices", {0.3, 1.3}); });
  }
  std::string data;
  const std::string_view script = viewer_script();
  if (script.empty()) {
    r.failures.push_back(
        "3D view: this gridwalk was built without the viewer (npm was not found at build time; "
        "install nodejs and npm and build again)");
  } else {
    try {
      data = script_safe(view_data(run, &r).dump());
      r.viewer = true;
    } catch (const std::exception& e) {
      r.failures.push_back(std::string("3D view: ") + e.what());
    }
  }

  std::ostringstream h;
  h << "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n"
    << "<title>gridwalk gate simulation: " << html_escape(run) << "</title>\n"
    << "<style>" << kStyle << "</style></head>\n<body>\n"
    << "<h1>gridwalk gate simulation</h1>\n<p>Run folder: <code>" << html_escape(run)
    << "</code></p>\n<h2>Summary</h2>\n"
    << summary_table(summary);
  if (!r.failures.empty()) {
    h << "<h2>Not made</h2>\n<ul>\n";
    for (const std::string& f : r.failures)
      h << "<li class=\"failure\">" << html_escape(f) << "</li>\n";
    h << "</ul>\n";
  }
  h << "<h2>3D view</h2>\n";
  if (r.viewer) {
    h << "<div id=\"view3d\"></div>\n"
      << "<p><input type=\"range\" id=\"time-slider\" min=\"0\" max=\"0\" value=\"0\"> "
      << "<span id=\"time-label\"></span></p>\n"
      << "<p id=\"view3d-status\">The 3D view needs JavaScript and WebGL.</p>\n";
  } else {
    h << "<p class=\"failure\">Not available (see above).</p>\n";
  }
  h << "<h2>Figures</h2>\n";
  for (const Figure& f : r.figures) {
    h << "<figure id=\"" << html_escape(f.stem) << "\"><a href=\"" << html_escape(f.stem)
      << ".svg\"><img src=\"" << html_escape(f.stem) << ".png\" alt=\"" << html_escape(f.title)
      << "\"></a>\n<figcaption><b>" << html_escape(f.title) << ".</b> " << html_escape(f.caption)
      << " (<a href=\"" << html_escape(f.stem) << ".svg\">SVG</a>)</figcaption></figure>\n";
  }
  if (r.viewer) {
    h << "<script type=\"application/json\" id=\"gridwalk-data\">" << data << "</script>\n"
      << "<script>" << script << "</script>\n";
  }
  h << "</body></html>\n";
  r.index_html = (fs::path(dir) / "index.html").string();
  write_bytes_atomically(r.index_html, h.str());
  return r;
}

}  // namespace gridwalk::report
