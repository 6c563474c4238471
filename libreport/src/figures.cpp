#include "gridwalk/report/figures.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "gridwalk/core/atomic_file.hpp"
#include "gridwalk/core/error.hpp"
#include "gridwalk/report/gnuplot.hpp"
#include "gridwalk/report/table.hpp"
#include "gridwalk/sim/scene.hpp"

namespace gridwalk::report {
namespace fs = std::filesystem;
namespace {

std::string path_in(const std::string& dir, const std::string& name) {
  return (fs::path(dir) / name).string();
}

std::string num(double v, int digits = 3) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << v;
  return s.str();
}

void write_png(const std::string& path, const cv::Mat& image) {
  std::vector<unsigned char> bytes;
  if (!cv::imencode(".png", image, bytes)) throw InputError(path + ": PNG encoding failed");
  write_bytes_atomically(
      path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

void make_dir(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (!fs::is_directory(dir, ec)) throw InputError(dir + ": cannot create the folder");
}

// The data folder of a figure folder (the images and tables the scripts read).
std::string data_dir(const std::string& dir) {
  const std::string d = path_in(dir, "data");
  make_dir(d);
  return d;
}

nlohmann::json read_json(const std::string& path) {
  try {
    return nlohmann::json::parse(read_file(path));
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path + ": not valid JSON (" + e.what() + ")");
  }
}

// A picture inside a plot, without axes (gnuplot draws the title and the legend).
const char* kImagePanel =
    "unset border; unset xtics; unset ytics; set size ratio -1; set margins 0,0,0,2\n";

}  // namespace

// --- trajectories ---------------------------------------------------------------------------
Figure plot_trajectory(const std::vector<Eigen::Vector3d>& estimate,
                       const std::vector<Eigen::Vector3d>& truth, const std::string& dir,
                       const std::string& stem, const std::string& caption) {
  if (estimate.empty()) throw InputError("trajectory figure: no poses");
  make_dir(dir);
  const std::string data = data_dir(dir);
  auto table = [](const std::vector<Eigen::Vector3d>& p) {
    std::ostringstream t;
    t << std::setprecision(9) << "x_m,z_m\n";
    for (const Eigen::Vector3d& v : p) t << v.x() << ',' << v.z() << '\n';
    return t.str();
  };
  write_bytes_atomically(path_in(data, stem + "_estimate.csv"), table(estimate));
  // The lateral range: the path's, widened to at least +-2 m so that a straight path reads.
  double x0 = 1e300, x1 = -1e300;
  for (const auto* p : {&estimate, &truth})
    for (const Eigen::Vector3d& v : *p) x0 = std::min(x0, v.x()), x1 = std::max(x1, v.x());
  const double xc = 0.5 * (x0 + x1), half = std::max(2.0, 0.6 * (x1 - x0));
  std::ostringstream gp;
  gp << "set datafile separator ','; set datafile columnheaders\n"
     << "set title 'The camera path from above (first camera frame)'\n"
     << "set xlabel 'x, right [m]'; set ylabel 'z, forward [m]'; set grid\n"
     << "set xrange [" << xc - half << ":" << xc + half << "]\n"
     << "set key outside bottom center horizontal\n"
     << "plot 'data/" << stem << "_estimate.csv' using 'x_m':'z_m' with linespoints pt 7 ps 0.4 "
     << "lw 2 lc rgb '#d62728' title 'estimate (stereo odometry)'";
  if (!truth.empty()) {
    write_bytes_atomically(path_in(data, stem + "_truth.csv"), table(truth));
    gp << ", 'data/" << stem << "_truth.csv' using 'x_m':'z_m' with lines lw 2 lc rgb '#1f4e9c' "
       << "title 'ground truth'";
  }
  gp << "\n";
  plot(gp.str(), path_in(dir, stem), 900, 900, dir);
  return {stem, "The camera path from above", caption};
}

// --- the map ----------------------------------------------------------------------------------

Figure plot_map_cells(const map::GridMap& m, const std::string& dir, const std::string& stem,
                      const MapViewOptions& options) {
  make_dir(dir);
  const map::GridSpec g = m.bounds();
  if (g.cell_count() == 0) throw InputError("map figure: the map stores no cells");
  const Eigen::Vector3d lo = g.min_corner(), hi = g.max_corner(), size = hi - lo;
  // Behind, to the left of and above the near end, looking at the middle.
  const Eigen::Vector3d target =
      lo + Eigen::Vector3d(0.55 * size.x(), 0.5 * size.y(), 0.3 * size.z());
  const double reach = size.norm();
  const Eigen::Vector3d eye = target + reach * Eigen::Vector3d(-0.55, -0.6, 0.45);
  sim::CameraModel camera;
  camera.width_px = 1200;
  camera.height_px = 640;
  camera.vfov_deg = 34;
  const cv::Mat3b image = render_map_view(m, look_at(eye, target), camera, options);
  const std::string data = data_dir(dir);
  write_png(path_in(data, stem + "_view.png"), image);
  const map::MapStats s = m.stats();
  std::ostringstream gp;
  gp << kImagePanel << "set title " << quoted("The map's cells (" + g.describe() + ")") << "\n"
     << "set key outside bottom center horizontal\n"
     << "plot 'data/" << stem << "_view.png' binary filetype=png with rgbimage notitle";
  if (options.occupied)
    gp << ", NaN with boxes fs solid lc rgb '#d7322a' title "
       << quoted("Occupied (" + std::to_string(s.occupied) + ")");
  if (options.hidden)
    gp << ", NaN with boxes fs solid lc rgb '#285ad2' title "
       << quoted("Hidden (" + std::to_string(s.hidden) + ")");
  if (options.out_of_view)
    gp << ", NaN with boxes fs solid lc rgb '#3caa3c' title "
       << quoted("OutOfView (" + std::to_string(s.out_of_view) + ")");
  gp << "\n";
  plot(gp.str(), path_in(dir, stem), 1200, 720, dir);
  return {stem, "The map as cells",
          "Occupied cells (p >= p_thd " + num(m.options().p_thd_pct, 0) + " %) opaque red, " +
              "Hidden blue and see-through" + (options.out_of_view ? ", OutOfView green" : "") +
              "; " + std::to_string(s.occupied) + " occupied, " + std::to_string(s.free) +
              " free, " + std::to_string(s.hidden) + " hidden, " + std::to_string(s.unknown) +
              " unknown, " + std::to_string(s.out_of_view) + " out of view, after " +
              std::to_string(m.frames()) + " frames."};
}

Figure plot_map_slices(const map::GridMap& m, const std::string& dir, const std::string& stem,
                       const std::vector<double>& heights_m, double y_m) {
  make_dir(dir);
  const map::GridSpec g = m.bounds();
  if (g.cell_count() == 0) throw InputError("map figure: the map stores no cells");
  const std::string data = data_dir(dir);
  map::CellReader reader(m);
  // Label codes: 0 out of view, 1 free, 2 unknown (in view, no range), 3 hidden, 4 occupied,
  auto code = [&](std::int64_t idx) {
    const std::uint32_t raw = reader.raw(g.key(idx));
    switch (map::cell::state(raw)) {
      case map::CellState::kOutOfView:
        return 0;
      case map::CellState::kHidden:
        return 3;
      case map::CellState::kUnknown:
        return 2;
      case map::CellState::kObserved:
        return m.occupancy_of_raw(raw) == map::Occupancy::kOccupied ? 4 : 1;
    }
    return 0;
  };
  std::vector<double> heights;
  for (const double h : heights_m)
    if (h >= g.min_corner().z() && h <= g.max_corner().z()) heights.push_back(h);
  const int panels = static_cast<int>(heights.size()) + 1;
  std::ostringstream gp;
  gp << "set multiplot layout " << panels << ",1 title " << quoted("Slices of the map's labels")
     << "\n"
     << "set palette defined (0 '#3caa3c', 1 '#ffffff', 2 '#b4b4b4', 3 '#285ad2', 4 '#d7322a')\n"
     << "set cbrange [-0.5:4.5]; set cbtics ('OutOfView' 0, 'Free' 1, 'Unknown' 2, 'Hidden' 3, "
        "'Occupied' 4); set palette maxcolors 5\n"
     << "set xlabel 'x [m]'; set size ratio -1\n";
  map::CellKey key;
  for (const double h : heights) {
    g.key_of(Eigen::Vector3d(g.origin.x(), g.origin.y(), h), &key);
    std::ostringstream mat;
    for (int j = 0; j < g.size.y(); ++j) {
      for (int i = 0; i < g.size.x(); ++i)
        mat << (i ? " " : "") << code(g.index(map::CellKey{i, j, key.k}));
      mat << '\n';
    }
    const std::string name = stem + "_z" + num(h, 2) + ".dat";
    write_bytes_atomically(path_in(data, name), mat.str());
    gp << "set ylabel 'y [m]'; set title " << quoted("z = " + num(g.center(key).z(), 2) + " m")
       << "\nplot 'data/" << name << "' matrix using (" << g.origin.x() << "+$1*" << g.resolution
       << "):(" << g.origin.y() << "+$2*" << g.resolution << "):3 with image notitle\n";
  }
  g.key_of(Eigen::Vector3d(g.origin.x(), y_m, g.origin.z()), &key);
  std::ostringstream mat;
  for (int k = 0; k < g.size.z(); ++k) {
    for (int i = 0; i < g.size.x(); ++i)
      mat << (i ? " " : "") << code(g.index(map::CellKey{i, key.j, k}));
    mat << '\n';
  }
  const std::string name = stem + "_y" + num(y_m, 2) + ".dat";
  write_bytes_atomically(path_in(data, name), mat.str());
  gp << "set ylabel 'z [m]'; set title " << quoted("y = " + num(g.center(key).y(), 2) + " m")
     << "\nplot 'data/" << name << "' matrix using (" << g.origin.x() << "+$1*" << g.resolution
     << "):(" << g.origin.z() << "+$2*" << g.resolution << "):3 with image notitle\n"
     << "unset multiplot\n";
  const double aspect = (g.size.y() * (panels - 1) + g.size.z()) / static_cast<double>(g.size.x());
  plot(gp.str(), path_in(dir, stem), 1400,
       std::clamp(static_cast<int>(180 + 1300 * aspect), 360, 2400), dir);
  std::string where;
  for (const double h : heights) where += "z = " + num(h, 2) + " m, ";
  return {stem, "Slices of the map",
          "The labels of the cells in horizontal slices at " + where + "and the vertical slice " +
              "along the path at y = " + num(y_m, 2) + " m."};
}

// --- stereo -----------------------------------------------------------------------------------
Figure plot_stereo(const cv::Mat& left, const stereo::DisparityImage& d, const std::string& dir,
                   const std::string& stem) {
  make_dir(dir);
  const std::string data = data_dir(dir);
  const int W = d.disparity_px.cols, H = d.disparity_px.rows;
  if (left.cols != W || left.rows != H)
    throw InputError("stereo figure: the left image is " + std::to_string(left.cols) + " x " +
                     std::to_string(left.rows) + ", the disparity " + std::to_string(W) + " x " +
                     std::to_string(H));
  write_png(path_in(data, stem + "_left.png"), left);
  // Disparity and rejection as float matrices (rows top to bottom), NaN where there is none.
  std::string disp(static_cast<std::size_t>(W) * H * sizeof(float), '\0');
  std::string rej(disp.size(), '\0');
  float* dp = reinterpret_cast<float*>(disp.data());
  float* rp = reinterpret_cast<float*>(rej.data());
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const float v = d.disparity_px(y, x);
      dp[y * W + x] = std::isfinite(v) ? v : std::nanf("");
      rp[y * W + x] = static_cast<float>(d.rejection(y, x));
    }
  write_bytes_atomically(path_in(data, stem + "_disparity.f32"), disp);
  write_bytes_atomically(path_in(data, stem + "_rejection.f32"), rej);
  const stereo::FilterCounts& c = d.counts;
  const double total = static_cast<double>(W) * H;
  std::ostringstream gp;
  gp << "set multiplot layout 1,3 title "
     << quoted("Stereo: " + std::to_string(W) + " x " + std::to_string(H) + ", " +
               num(100.0 * c.valid() / total, 1) + " % of the pixels with a disparity")
     << "\n"
     << kImagePanel << "set bmargin 7; set title 'Left image'\n"
     << "plot 'data/" << stem << "_left.png' binary filetype=png with rgbimage notitle\n"
     << "set title 'Disparity [px] (black: none)'; set palette rgb 33,13,10\n"
     << "set object 1 rectangle from graph 0,0 to graph 1,1 behind fc rgb 'black' fs solid\n"
     << "set cbrange [" << d.min_disparity << ":" << d.min_disparity + d.num_disparities - 1
     << "]; set colorbox horizontal user origin graph 0.05,-0.1 size graph 0.9,0.04\n"
     << "plot 'data/" << stem << "_disparity.f32' binary array=(" << W << "," << H
     << ") format='%float' flipy with image notitle\n"
     << "unset object 1; set title 'Removed by (pixels)'\n";
  // One colour per reason; the tics name each with its count.
  const char* colours[stereo::kRejectionCount] = {"#f0f0f0", "#404040", "#8c564b", "#e377c2",
                                                  "#ff7f0e", "#1f77b4", "#2ca02c", "#9467bd",
                                                  "#17becf", "#d62728"};
  gp << "set palette maxcolors " << stereo::kRejectionCount << "; set palette defined (";
  std::ostringstream keys;
  for (int r = 0; r < stereo::kRejectionCount; ++r) {
    gp << (r ? ", " : "") << r << " '" << colours[r] << "'";
    const std::int64_t n = c.by_reason[static_cast<std::size_t>(r)];
    if (n == 0) continue;
    keys << ", NaN with boxes fs solid lc rgb '" << colours[r] << "' title "
         << quoted(std::string(r == 0 ? "valid"
                                      : stereo::rejection_name(static_cast<stereo::Rejection>(r))) +
                   " " + std::to_string(n));
  }
  gp << ")\nset cbrange [-0.5:" << stereo::kRejectionCount - 0.5 << "]; unset colorbox\n"
     << "set key outside bottom center horizontal maxrows 3 font ',9'\n"
     << "plot 'data/" << stem << "_rejection.f32' binary array=(" << W << "," << H
     << ") format='%float' flipy with image notitle" << keys.str() << "\nunset multiplot\n";
  plot(gp.str(), path_in(dir, stem), 1800, std::max(480, 1800 * H / W / 3 + 240), dir);
  std::string counts;
  for (int r = 1; r < stereo::kRejectionCount; ++r)
    if (c.by_reason[static_cast<std::size_t>(r)] > 0)
      counts += std::string(counts.empty() ? "" : ", ") +
                stereo::rejection_name(static_cast<stereo::Rejection>(r)) + " " +
                std::to_string(c.by_reason[static_cast<std::size_t>(r)]);
  return {stem, "Stereo and its filters",
          "Left image, disparity (" + std::to_string(c.valid()) + " pixels), and the pixels " +
              "each filter removed: " + counts + "."};
}

// --- the gate run -----------------------------------------------------------------------------

namespace {
// Fig. 13's x range: to the last slice, or half a metre past the last step.
double fig13_x_max(const Table& space, const Table& steps) {
  return std::max(space.rows() ? space.column("x_m").back() : 1.0,
                  steps.rows() ? steps.column("x_m").back() + 0.5 : 1.0);
}
}  // namespace

Figure plot_fig13(const std::string& run, const std::string& dir) {
  make_dir(dir);
  const sim::Scene scene = sim::load_scene(path_in(run, "scene.yaml"));
  const Table space = Table::read(path_in(run, "fig13_space.csv"));
  const Table steps = Table::read(path_in(run, "fig13_steps.csv"));
  const std::vector<double>& rh = steps.column("robot_height_m");
  const std::vector<double>& rw = steps.column("robot_width_m");
  (void)space.column("free_height_m");
  const double x_max = fig13_x_max(space, steps);
  std::ostringstream gp, boxes_h, boxes_w;
  int obj = 1;
  for (const sim::Gate& g : scene.gates) {
    const double x0 = g.x, x1 = g.x + std::max(g.thickness, 0.04);
    for (const sim::Opening& o : g.openings) {
      boxes_h << "set object " << obj++ << " rectangle from " << x0 << "," << o.bottom << " to "
              << x1 << "," << o.bottom + o.height << " fs empty border lc rgb '#1f4e9c' lw 2\n";
      boxes_w << "set object " << obj++ << " rectangle from " << x0 << ",0 to " << x1 << ","
              << o.width << " fs empty border lc rgb '#1f4e9c' lw 2\n";
    }
  }
  const std::string sp = quoted(fs::absolute(path_in(run, "fig13_space.csv")).string());
  const std::string st = quoted(fs::absolute(path_in(run, "fig13_steps.csv")).string());
  gp << "set datafile separator ','; set datafile columnheaders\n"
     << "set multiplot layout 2,1 title 'Movable space along the path (Fig. 13)'\n"
     << "set xrange [0:" << x_max << "]; set grid; set key outside right top\n"
     << "set xlabel 'x [m]'; set ylabel 'height [m]'; set yrange [0:2.0]\n"
     << boxes_h.str() << "plot " << sp
     << " using 'x_m':'free_height_m' with lines lw 2 lc rgb '#d62728' title "
     << "'free height (map)', " << st
     << " using 'x_m':'robot_height_m' with points pt 7 ps 0.6 lc rgb '#2ca02c' title "
        "'robot height (step)', NaN with lines lw 2 lc rgb '#1f4e9c' title 'opening (true)'\n"
     << "unset object\n"
     << boxes_w.str() << "set ylabel 'width [m]'; set yrange [0:2.2]\n"
     << "plot " << sp << " using 'x_m':'free_width_m' with lines lw 2 lc rgb '#d62728' title "
     << "'free width (map)', " << st
     << " using 'x_m':'robot_width_m' with points pt 7 ps 0.6 lc rgb '#2ca02c' title "
        "'robot width (step)', NaN with lines lw 2 lc rgb '#1f4e9c' title 'opening (true)'\n"
     << "unset multiplot\n";
  plot(gp.str(), path_in(dir, "fig13"), 1400, 760, dir);
  const double h_min = rh.empty() ? 0 : *std::min_element(rh.begin(), rh.end());
  const double w_min = rw.empty() ? 0 : *std::min_element(rw.begin(), rw.end());
  return {"fig13", "Fig. 13: the movable space and the robot",
          "Free height and width along the path as the map showed them (red), the robot's height "
          "and width at each of the " +
              std::to_string(steps.rows()) + " steps (green; lowest " + num(h_min, 3) +
              " m, narrowest " + num(w_min, 3) + " m) and the " +
              std::to_string(scene.gates.size()) + " openings (blue boxes)."};
}

Figure plot_fig13_top(const std::string& run, const std::string& dir) {
  make_dir(dir);
  const sim::Scene scene = sim::load_scene(path_in(run, "scene.yaml"));
  const Table space = Table::read(path_in(run, "fig13_space.csv"));
  const Table steps = Table::read(path_in(run, "fig13_steps.csv"));
  const std::vector<double>& sy = steps.column("y_m");
  (void)space.column("left_y_m");
  (void)space.column("right_y_m");
  const double x_max = fig13_x_max(space, steps);
  std::ostringstream gp, walls;
  int obj = 1;
  double y_lo = -1.0, y_hi = 1.0;
  for (const sim::Gate& g : scene.gates) {
    // The board's solid parts across, at its height of the walking robot (below 1 m).
    for (const sim::Box& b : g.parts()) {
      if (b.min.z() > 1.0) continue;
      walls << "set object " << obj++ << " rectangle from " << b.min.x() << "," << b.min.y()
            << " to " << b.max.x() << "," << b.max.y()
            << " fs solid 0.6 noborder fc rgb '#1f4e9c'\n";
    }
    y_lo = std::min(y_lo, g.board_center_y - 0.5 * g.board_width);
    y_hi = std::max(y_hi, g.board_center_y + 0.5 * g.board_width);
  }
  for (const sim::Box& b : scene.boxes) {
    if (b.min.z() > 1.0 || b.max.x() > x_max + 1) continue;
    walls << "set object " << obj++ << " rectangle from " << b.min.x() << "," << b.min.y() << " to "
          << b.max.x() << "," << b.max.y() << " fs solid 0.6 noborder fc rgb '#1f4e9c'\n";
  }
  const double half = std::min(1.6, std::max(std::abs(y_lo), std::abs(y_hi)));
  const std::string sp = quoted(fs::absolute(path_in(run, "fig13_space.csv")).string());
  const std::string st = quoted(fs::absolute(path_in(run, "fig13_steps.csv")).string());
  gp << "set datafile separator ','; set datafile columnheaders\n"
     << "set title 'The movable space from above: the free run across the path (Fig. 13)'\n"
     << "set xrange [0:" << x_max << "]; set yrange [" << -half << ":" << half << "]\n"
     << "set grid; set key outside bottom center horizontal\n"
     << "set xlabel 'x [m]'; set ylabel 'y (left) [m]'\n"
     << walls.str() << "plot " << sp
     << " using 'x_m':'right_y_m':'left_y_m' with filledcurves fc rgb '#f4c7c3' fs transparent "
        "solid 0.6 title 'free run at the robot height (map)', "
     << sp << " using 'x_m':'y_m' with lines lw 1 dt 2 lc rgb '#d62728' title 'planned path', "
     << st
     << " using 'x_m':'y_m' with linespoints pt 7 ps 0.6 lw 2 lc rgb '#2ca02c' title "
        "'steps walked (mid-soles)', NaN with boxes fs solid 0.6 fc rgb '#1f4e9c' title "
        "'boards and boxes (true, below 1 m)'\n";
  plot(gp.str(), path_in(dir, "fig13_top"), 1400, 700, dir);
  double y_min = 0, y_max = 0;
  for (double v : sy) y_min = std::min(y_min, v), y_max = std::max(y_max, v);
  return {"fig13_top", "Fig. 13 from above: the free run around the path walked",
          "The free run across the path that holds the robot at its height, slice by slice as "
          "the map showed it (red band), the steps' mid-soles points (green: " +
              std::to_string(steps.rows()) + " steps, y from " + num(y_min, 3) + " to " +
              num(y_max, 3) + " m) and the scene's solids below 1 m (blue)."};
}

Figure plot_paths(const std::string& run, const std::string& dir) {
  make_dir(dir);
  const Table paths = Table::read(path_in(run, "paths.csv"));
  const std::vector<double>& e = paths.column("estimate_error_m");
  const std::vector<double>& o = paths.column("odometry_error_m");
  (void)paths.column("true_x_m");
  if (paths.rows() == 0) throw InputError(path_in(run, "paths.csv") + ": no rows");
  const std::string p = quoted(fs::absolute(path_in(run, "paths.csv")).string());
  // With the truth as the pose source the map and the plans used the truth; the estimate (legs
  // + IMU then) ran beside it.
  const std::string source = read_json(path_in(run, "summary.json")).value("pose_source", "");
  const std::string used = source == "truth" ? "estimate (beside; the map used the truth)"
                                             : "estimate (the map and the plans used it)";
  std::ostringstream gp;
  gp << "set datafile separator ','; set datafile columnheaders\n"
     << "set multiplot layout 2,1 title 'Where the robot thought it was: the root at each view'\n"
     << "set grid; set key outside right top\n"
     << "set xlabel 'x [m]'; set ylabel 'y (left) [m]'\n"
     << "plot " << p
     << " using 'true_x_m':'true_y_m' with lines lw 3 lc rgb '#1f4e9c' title "
        "'truth', "
     << p << " using 'estimate_x_m':'estimate_y_m' with lines lw 2 lc rgb '#d62728' title '" << used
     << "', " << p
     << " using 'odometry_x_m':'odometry_y_m' with lines lw 2 dt 2 lc rgb '#2ca02c' title "
        "'legs + IMU alone'\n"
     << "set xlabel 't [s]'; set ylabel 'position error [m]'\n"
     << "plot " << p
     << " using 't_s':'estimate_error_m' with lines lw 2 lc rgb '#d62728' title "
        "'estimate', "
     << p
     << " using 't_s':'odometry_error_m' with lines lw 2 dt 2 lc rgb '#2ca02c' title "
        "'legs + IMU alone'\n"
     << "unset multiplot\n";
  plot(gp.str(), path_in(dir, "paths"), 1400, 900, dir);
  const double e_max = *std::max_element(e.begin(), e.end());
  const double o_max = *std::max_element(o.begin(), o.end());
  return {"paths", "Where the robot thought it was",
          "The root's true path, the estimate the map and the plans used, and the legs + IMU "
          "alone, at the " +
              std::to_string(paths.rows()) + " mapped views; largest errors " + num(e_max, 3) +
              " m (estimate, " + num(e.back(), 3) + " m at the end) and " + num(o_max, 3) +
              " m (legs + IMU alone)."};
}

Figure plot_zmp_com(const std::string& run, const std::string& dir) {
  make_dir(dir);
  const Table pattern = Table::read(path_in(run, "pattern.csv"));
  const Table feet = Table::read(path_in(run, "footsteps.csv"));
  const Table trace = Table::read(path_in(run, "trace.csv"));
  const std::string data = data_dir(dir);
  // The footprints as closed outlines, left and right apart.
  std::ostringstream outline[2];
  outline[0] << "x_m,y_m\n";
  outline[1] << "x_m,y_m\n";
  const auto& left = feet.column("left");
  for (std::size_t i = 0; i < feet.rows(); ++i) {
    const double x = feet.column("x_m")[i], y = feet.column("y_m")[i],
                 yaw = feet.column("yaw_rad")[i];
    const double xs[2] = {feet.column("sole_x_min_m")[i], feet.column("sole_x_max_m")[i]};
    const double ys[2] = {feet.column("sole_y_min_m")[i], feet.column("sole_y_max_m")[i]};
    const int corner[5][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}, {0, 0}};
    std::ostringstream& o = outline[left[i] > 0.5 ? 0 : 1];
    for (const auto& c : corner) {
      const double px = xs[c[0]], py = ys[c[1]];
      o << x + std::cos(yaw) * px - std::sin(yaw) * py << ','
        << y + std::sin(yaw) * px + std::cos(yaw) * py << '\n';
    }
    o << '\n';
  }
  write_bytes_atomically(path_in(data, "footprints_left.dat"), outline[0].str());
  write_bytes_atomically(path_in(data, "footprints_right.dat"), outline[1].str());
  // The measured CoP where the soles bear weight.
  std::ostringstream cop;
  cop << "x_m,y_m\n";
  const auto &fl = trace.column("normal_force_left_n"), &fr = trace.column("normal_force_right_n");
  const auto &cx = trace.column("cop_x"), &cy = trace.column("cop_y");
  for (std::size_t i = 0; i < trace.rows(); i += 4)
    if (fl[i] + fr[i] > 50) cop << cx[i] << ',' << cy[i] << '\n';
  write_bytes_atomically(path_in(data, "cop.dat"), cop.str());
  const auto& xs = pattern.column("com_x_m");
  (void)pattern.column("zmp_ref_x_m");
  const double x_end = xs.empty() ? 1 : *std::max_element(xs.begin(), xs.end()) + 0.3;
  const int panels = std::clamp(static_cast<int>(std::ceil(x_end / 4.0)), 1, 4);
  const double span = std::max(1.0, std::ceil(x_end / panels * 2) / 2);
  const std::string pc = quoted(fs::absolute(path_in(run, "pattern.csv")).string());
  std::ostringstream gp2;
  gp2 << "set multiplot layout " << panels << ",1 title "
      << quoted("ZMP and CoM over the support polygons (top view)") << "\n"
      << "set size ratio -1; set grid; set key outside right top; set ylabel 'y [m]'\n"
      << "set yrange [-0.45:0.45]; set datafile separator ','; set datafile columnheaders\n";
  for (int p = 0; p < panels; ++p) {
    gp2 << "set xrange [" << p * span - 0.2 << ":" << (p + 1) * span << "]\n"
        << (p + 1 == panels ? "set xlabel 'x [m]'\n" : "unset xlabel\n")
        << "plot 'data/footprints_left.dat' using 1:2 with lines lc rgb '#2c6fbb' title "
           "'left sole', 'data/footprints_right.dat' using 1:2 with lines lc rgb '#d08a1c' title "
           "'right sole', 'data/cop.dat' using 1:2 with dots lc rgb '#7f7f7f' title 'CoP "
           "(physics)', "
        << pc << " using 'zmp_ref_x_m':'zmp_ref_y_m' with lines lw 2 "
        << "lc rgb 'black' title 'ZMP (planned)', " << pc
        << " using 'com_x_m':'com_y_m' with lines lw 2 lc rgb "
           "'#2ca02c' title 'CoM (planned)'\n";
  }
  gp2 << "unset multiplot\n";
  plot(gp2.str(), path_in(dir, "zmp_com"), 1500, 180 + 260 * panels, dir);
  return {"zmp_com", "ZMP and CoM over the support polygons",
          "Top view: the " + std::to_string(feet.rows()) +
              " sole placements (blue left, orange right), the planned ZMP (black) and CoM "
              "(green), and the CoP measured from the contact forces in physics (grey)."};
}

Figure plot_attitude(const std::string& run, const std::string& dir) {
  make_dir(dir);
  const Table trace = Table::read(path_in(run, "trace.csv"));
  const std::string tc = quoted(fs::absolute(path_in(run, "trace.csv")).string());
  std::ostringstream gp;
  gp << "set datafile separator ','; set datafile columnheaders\n"
     << "set multiplot layout 3,1 title 'The walk in physics'\n"
     << "set grid; set key outside right top\n"
     << "set ylabel 'trunk [deg]'\n"
     << "plot " << tc << " using 't':'trunk_roll_deg' with lines lc rgb '#1f77b4' title 'roll', "
     << tc << " using 't':'trunk_pitch_deg' with lines lc rgb '#d62728' title 'pitch'\n"
     << "set ylabel 'CoP margin [mm]'\n"
     << "plot " << tc
     << " using 't':(column('normal_force_left_n')+column('normal_force_right_n') "
        "> 50 ? 1000*column('cop_margin_m') : NaN) with lines lc rgb '#2ca02c' title "
        "'to the support edge'\n"
     << "set ylabel 'slip [mm]'; set xlabel 't [s]'\n"
     << "plot " << tc
     << " using 't':(1000*column('slip_m')) with lines lc rgb '#9467bd' title "
        "'stance sole drift'\n"
     << "unset multiplot\n";
  plot(gp.str(), path_in(dir, "attitude"), 1400, 820, dir);
  const auto& roll = trace.column("trunk_roll_deg");
  const auto& pitch = trace.column("trunk_pitch_deg");
  double r = 0, p = 0;
  for (std::size_t i = 0; i < trace.rows(); ++i) {
    r = std::max(r, std::abs(roll[i]));
    p = std::max(p, std::abs(pitch[i]));
  }
  return {"attitude", "The walk in physics",
          "Trunk roll and pitch (largest " + num(r, 2) + " and " + num(p, 2) +
              " deg), the measured CoP's margin to the edge of the soles in contact, and the "
              "stance soles' slip."};
}

Figure plot_snapshots(const std::string& run, const std::string& dir, int count) {
  if (count < 1 || count > 24)
    throw InputError("snapshots: count = " + std::to_string(count) + " (1 to 24)");
  make_dir(dir);
  const sim::Scene scene = sim::load_scene(path_in(run, "scene.yaml"));
  const nlohmann::json postures = read_json(path_in(run, "postures.json"));
  const std::string src = path_in(run, "postures.json");
  if (!postures.contains("times") || !postures.contains("poses") || !postures.contains("links") ||
      postures["times"].empty())
    throw InputError(src + ": no postures (times, poses, links)");
  const auto& times = postures["times"];
  const auto& links = postures["links"];
  std::vector<Eigen::Vector3d> half;
  for (const auto& l : links) half.emplace_back(l["half"][0], l["half"][1], l["half"][2]);
  sim::CameraModel camera;
  camera.width_px = 480;
  camera.height_px = 360;
  camera.vfov_deg = 45;
  sim::RenderOptions ro;
  ro.threads = 2;
  const sim::Renderer renderer(scene, camera, ro);
  const std::string data = data_dir(dir);
  const int n = std::min<int>(count, static_cast<int>(times.size()));
  std::ostringstream gp;
  const int columns = std::min(4, n), rows = (n + columns - 1) / columns;
  gp << "set multiplot layout " << rows << "," << columns << " title "
     << quoted("The robot in the scene (Fig. 14)") << "\n"
     << kImagePanel;
  std::string when;
  for (int k = 0; k < n; ++k) {
    const std::size_t i =
        n == 1 ? times.size() - 1
               : static_cast<std::size_t>(std::llround(k * (times.size() - 1.0) / (n - 1)));
    const auto& pose = postures["poses"][i];
    if (pose.size() != half.size())
      throw InputError(src + ": posture " + std::to_string(i) + " has " +
                       std::to_string(pose.size()) + " boxes (" + std::to_string(half.size()) +
                       " links)");
    std::vector<sim::OrientedBox> boxes;
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    for (std::size_t b = 0; b < pose.size(); ++b) {
      sim::OrientedBox ob;
      const auto& p = pose[b];
      ob.X_WB.translation() = Eigen::Vector3d(p[0], p[1], p[2]);
      ob.X_WB.linear() = Eigen::Quaterniond(p[6].get<double>(), p[3].get<double>(),
                                            p[4].get<double>(), p[5].get<double>())
                             .normalized()
                             .toRotationMatrix();
      ob.half_size = half[b];
      ob.bgr = cv::Vec3b(215, 215, 215);
      centre += ob.X_WB.translation();
      boxes.push_back(ob);
    }
    centre /= std::max<std::size_t>(1, boxes.size());
    const Eigen::Vector3d target(centre.x() + 0.3, centre.y(), 0.75);
    const Eigen::Vector3d eye = target + Eigen::Vector3d(-1.9, -2.9, 1.5);
    const cv::Mat3b img = renderer.render_snapshot(look_at(eye, target), boxes);
    const std::string name = "snapshot_" + std::to_string(k) + ".png";
    write_png(path_in(data, name), img);
    const double t = times[i].get<double>();
    when += (k ? ", " : "") + num(t, 1);
    gp << "set title " << quoted("t = " + num(t, 1) + " s, x = " + num(centre.x(), 2) + " m")
       << "\nplot 'data/" << name << "' binary filetype=png with rgbimage notitle\n";
  }
  gp << "unset multiplot\n";
  plot(gp.str(), path_in(dir, "snapshots"), 1600, 60 + rows * 330, dir);
  return {"snapshots", "Fig. 14: snapshots",
          "The robot's collision boxes in the scene (boards see-through) from a camera that "
          "follows it, at t = " +
              when + " s."};
}

Figure plot_fig9(const std::string& with_dir, const std::string& without_dir,
                 const std::string& dir) {
  make_dir(dir);
  const Table pw = Table::read(path_in(with_dir, "pattern.csv"));
  const Table tw = Table::read(path_in(with_dir, "trace.csv"));
  const Table to = Table::read(path_in(without_dir, "trace.csv"));
  (void)pw.column("com_error_x_m"), (void)tw.column("trunk_roll_deg"),
      (void)to.column("trunk_roll_deg");
  const std::string p = quoted(fs::absolute(path_in(with_dir, "pattern.csv")).string());
  const std::string a = quoted(fs::absolute(path_in(with_dir, "trace.csv")).string());
  const std::string b = quoted(fs::absolute(path_in(without_dir, "trace.csv")).string());
  std::ostringstream gp;
  gp << "set datafile separator ','; set datafile columnheaders\n"
     << "set multiplot layout 3,1 title 'CoM compensation of the upper body (Fig. 9)'\n"
     << "set grid; set key outside right top; set xrange [0:"
     << (pw.rows() ? pw.column("t_s").back() : 1.0) << "]\n"
     << "set ylabel 'c_err [mm]'\n"
     << "plot " << p << " using 't_s':(1000*column('com_error_x_m')) with lines lc rgb '#d62728' "
     << "title 'forward', " << p
     << " using 't_s':(1000*column('com_error_y_m')) with lines lc rgb '#1f77b4' title 'left'\n"
     << "set ylabel 'roll [deg]'\n"
     << "plot " << a << " using 't':'trunk_roll_deg' with lines lc rgb '#2ca02c' title "
     << "'with compensation', " << b
     << " using 't':'trunk_roll_deg' with lines lc rgb '#7f7f7f' title 'without'\n"
     << "set ylabel 'pitch [deg]'; set xlabel 't [s]'\n"
     << "plot " << a << " using 't':'trunk_pitch_deg' with lines lc rgb '#2ca02c' title "
     << "'with compensation', " << b
     << " using 't':'trunk_pitch_deg' with lines lc rgb '#7f7f7f' title 'without'\n"
     << "unset multiplot\n";
  plot(gp.str(), path_in(dir, "fig9"), 1400, 820, dir);
  auto peak = [](const Table& t, const char* c) {
    double m = 0;
    for (const double v : t.column(c)) m = std::max(m, std::abs(v));
    return m;
  };
  return {"fig9", "Fig. 9: CoM compensation",
          "The upper body's CoM deviation c_err in the pattern (largest " +
              num(1000 * peak(pw, "com_error_x_m"), 1) + " mm forward, " +
              num(1000 * peak(pw, "com_error_y_m"), 1) +
              " mm left), and the trunk's roll and pitch in physics with compensation (largest " +
              num(peak(tw, "trunk_roll_deg"), 2) + " / " + num(peak(tw, "trunk_pitch_deg"), 2) +
              " deg) and without (" + num(peak(to, "trunk_roll_deg"), 2) + " / " +
              num(peak(to, "trunk_pitch_deg"), 2) + " deg)."};
}

}  // namespace gridwalk::report
