// gridwalk render, map, compare and bench map.
#include <octomap/OcTree.h>
#include <sys/resource.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <functional>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <thread>

#include "cli_util.hpp"
#include "gridwalk/core/atomic_file.hpp"
#include "gridwalk/core/error.hpp"
#include "gridwalk/core/stderr_capture.hpp"
#include "gridwalk/map/dense_map.hpp"
#include "gridwalk/map/map_builder.hpp"
#include "gridwalk/map/map_compare.hpp"
#include "gridwalk/map/map_export.hpp"
#include "gridwalk/map/octomap_layer.hpp"
#include "gridwalk/map/sparse_map.hpp"
#include "gridwalk/map/stereo_depth.hpp"
#include "gridwalk/odometry/trajectory.hpp"
#include "gridwalk/report/figures.hpp"
#include "gridwalk/sim/renderer.hpp"
#include "gridwalk/sim/scene.hpp"
#include "gridwalk/stereo/dataset.hpp"
#include "gridwalk/stereo/image_io.hpp"

namespace gridwalk::tools {
namespace {

namespace fs = std::filesystem;
using map::DenseGridMap;
using map::GridSpec;

void make_folder(const std::string& option, const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (!fs::is_directory(dir, ec))
    throw InputError(option + " = " + dir + " (cannot create the folder)");
}

nlohmann::json grid_json(const GridSpec& g) {
  return {{"origin", {g.origin.x(), g.origin.y(), g.origin.z()}},
          {"size", {g.size.x(), g.size.y(), g.size.z()}},
          {"resolution", g.resolution},
          {"cells", g.cell_count()}};
}

void write_json(const std::string& path, const nlohmann::json& j) {
  write_bytes_atomically(path, j.dump(2) + "\n");
}

// --- gridwalk render -----------------------------------------------------------------------
struct RenderArgs {
  std::string scene, poses, out;
  sim::CameraModel camera;
  sim::RenderOptions render;
};

int run_render(const RenderArgs& a) {
  const sim::Scene scene = sim::load_scene(a.scene);
  const std::vector<StampedPose> poses = read_tum(a.poses);
  const sim::Renderer renderer(scene, a.camera, a.render);
  stereo::create_dataset_folders(a.out);
  const fs::path dir(a.out);
  Progress progress("render", poses.size());
  std::vector<double> ms;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const double t0 = now_s();
    const sim::RenderedFrame f = renderer.render_stereo(poses[i].X_WS, i);
    ms.push_back(1000 * (now_s() - t0));
    const std::string name = stereo::frame_name(i);
    stereo::write_image((dir / "left" / (name + ".png")).string(), f.left);
    stereo::write_image((dir / "right" / (name + ".png")).string(), f.right);
    stereo::write_pfm((dir / "depth" / (name + ".pfm")).string(), f.depth_m);
    progress.update(i + 1);
  }
  stereo::save_calibration_yaml((fs::path(a.out) / "calib.yaml").string(), a.camera.calibration());
  write_tum((fs::path(a.out) / "poses.txt").string(), poses);
  write_bytes_atomically((fs::path(a.out) / "scene.yaml").string(), sim::format_scene(scene));
  print_json({{"frames", poses.size()},
              {"out", a.out},
              {"width", a.camera.width_px},
              {"height", a.camera.height_px},
              {"render_ms_median", median(ms)}});
  return 0;
}

// --- gridwalk map --------------------------------------------------------------------------
struct MapArgs {
  std::vector<std::string> datasets;
  std::string out, grid, clip, band = "auto", resume, depth_range = "auto", resolution = "auto",
                               poses, camera_height = "auto";
  double p_thd = 80, max_pose_gap = 0.02;
  bool octomap = false, true_depth = false, no_figures = false, odometry = false;
  std::string poses_frame = "dataset";
  int window = 15, threads = 1, jobs = 1, block_edge = 16;
  int checkpoint = 0;    // save map.gwm every this many mapped frames (0: at the end only)
  long first_frame = 0;  // start at this frame of the dataset (after a killed run)
};

// The settings of one dataset: the options, with "auto" resolved for its layout and rig.
struct DatasetSettings {
  map::MapBuilderOptions builder;
  map::DatasetMapOptions run;
  std::string band_rule, depth_rule;
};

void parse_box(const std::string& option, const std::string& text, Eigen::Vector3d* lo,
               Eigen::Vector3d* hi) {
  // "xmin:xmax,ymin:ymax,zmin:zmax"; an empty side (":2", "-1:", or ":") is open.
  std::vector<std::string> axes;
  std::stringstream s(text);
  std::string part;
  while (std::getline(s, part, ',')) axes.push_back(part);
  if (axes.size() != 3)
    throw InputError(option + " = " + text + " (expected xmin:xmax,ymin:ymax,zmin:zmax in metres)");
  for (int a = 0; a < 3; ++a) {
    const std::string& p = axes[static_cast<std::size_t>(a)];
    const auto colon = p.find(':');
    if (colon == std::string::npos)
      throw InputError(option + " = " + text + " (expected min:max for each axis)");
    auto value = [&](const std::string& v, double open) {
      if (v.empty()) return open;
      char* end = nullptr;
      const double x = std::strtod(v.c_str(), &end);
      if (end == v.c_str() || *end != '\0' || !std::isfinite(x))
        throw InputError(option + " = " + text + " (" + v + " is not a number)");
      return x;
    };
    (*lo)[a] = value(p.substr(0, colon), -1e9);
    (*hi)[a] = value(p.substr(colon + 1), 1e9);
    if (!((*lo)[a] < (*hi)[a])) throw InputError(option + " = " + text + " (min >= max)");
  }
}

// The cell size given (> 0), or 0 for auto. @throws InputError on a bad value.
double resolution_given(const MapArgs& a) {
  if (a.resolution == "auto") return 0;
  char* end = nullptr;
  const double r = std::strtod(a.resolution.c_str(), &end);
  if (end == a.resolution.c_str() || *end != '\0' || !(r >= 1e-4) || !std::isfinite(r))
    throw InputError("--resolution = " + a.resolution +
                     " (expected a cell size of at least 0.0001 m, or auto)");
  return r;
}

DatasetSettings settings_for(const MapArgs& a, const stereo::StereoDataset& d) {
  DatasetSettings s;
  const map::DatasetDefaults def = map::dataset_defaults(d, resolution_given(a));
  map::MapBuilderOptions& b = s.builder;
  b.resolution_m = def.resolution_m;
  b.map.p_thd_pct = a.p_thd;
  b.map.threads = a.threads;
  if (a.band != "auto") {
    parse_pair("--band", a.band, &b.map.band_near_m, &b.map.band_far_m);
    s.band_rule = "given";
  } else {
    b.map.band_near_m = def.band_near_m, b.map.band_far_m = def.band_far_m;
    s.band_rule = def.band_rule;
  }
  b.map.validate();
  if (!a.grid.empty()) {
    b.fixed_grid = true;
    map::parse_bounds("--grid", a.grid, &b.grid_min, &b.grid_max);
  }
  if (!a.clip.empty()) parse_box("--clip", a.clip, &b.sparse.clip_min, &b.sparse.clip_max);
  b.sparse.block_edge = a.block_edge;
  b.octomap = a.octomap;
  map::DatasetMapOptions& r = s.run;
  if (a.depth_range != "auto") {
    parse_pair("--depth-range", a.depth_range, &r.stereo.depth_near_m, &r.stereo.depth_far_m);
    s.depth_rule = "given";
  } else {
    r.stereo.depth_near_m = def.depth_near_m, r.stereo.depth_far_m = def.depth_far_m;
    s.depth_rule = def.depth_rule;
  }
  r.stereo.matcher.window = a.window;
  r.stereo.matcher.threads = a.threads;
  r.true_depth = a.true_depth;
  return s;
}

nlohmann::json matrix_json(const Eigen::Isometry3d& X) {
  nlohmann::json m = nlohmann::json::array();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m.push_back(X.matrix()(r, c));
  return m;
}

std::int64_t peak_rss_bytes() {
  struct rusage u {};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<std::int64_t>(u.ru_maxrss) * 1024;
}

void say(const std::string& line) {
  const std::lock_guard<std::recursive_mutex> lock(stderr_mutex());
  std::cerr << line << std::endl;
}

// One dataset into OUT: the map and its files. Returns the summary and the exit code (0, 1 when
// figures failed, 130 when interrupted). @throws InputError when nothing could be mapped.
std::pair<nlohmann::json, int> map_one(const MapArgs& a, const stereo::StereoDataset& dataset,
                                       const std::string& out_dir, const std::string& label,
                                       const nlohmann::json& extra = nlohmann::json::object()) {
  DatasetSettings st = settings_for(a, dataset);
  map::StereoDepth(dataset.calibration, st.run.stereo);  // bad stereo options: before any file
  if (a.first_frame < 0 ||
      (a.first_frame > 0 && a.first_frame >= static_cast<long>(dataset.size())))
    throw InputError("--first-frame = " + std::to_string(a.first_frame) + " (the dataset has " +
                     std::to_string(dataset.size()) + " frames)");
  const fs::path out(out_dir);
  st.builder.checkpoint_every = a.checkpoint;
  st.builder.checkpoint_path = (out / "map.gwm").string();
  std::optional<map::MapBuilder> builder;
  if (!a.resume.empty()) {
    builder.emplace(map::load_grid_map(a.resume), st.builder);
  } else {
    builder.emplace(st.builder);
  }
  make_folder("--out", out_dir);
  make_folder("--out", (out / "slices").string());
  std::optional<map::DepthFrame> first_view;
  Progress progress(label, dataset.size());
  st.run.first_frame = static_cast<std::size_t>(a.first_frame);
  st.run.interrupted = [] { return interrupted(); };
  st.run.progress = [&](std::size_t done, std::size_t, const std::string& note) {
    progress.update(done, note);
  };
  st.run.on_failure = [&](const map::FrameFailure& f) {
    say("gridwalk map: " + label + ": skipping frame " + std::to_string(f.frame) + ": " + f.reason);
  };
  st.run.first_frame_hook = [&](std::size_t, const map::DepthFrame& f) { first_view = f; };
  const map::DatasetMapResult res = map::map_dataset(dataset, &*builder, st.run);
  if (res.interrupted) {
    say("gridwalk map: " + label + ": interrupted after " + std::to_string(res.stopped_at) +
        " of " + std::to_string(dataset.size()) + " frames; writing what there is");
  }
  if (res.mapped == 0 && res.interrupted) {
    say("gridwalk map: " + label + ": interrupted before any frame was mapped; nothing written");
    return {nlohmann::json{{"interrupted", true}, {"frames", 0}}, kInterruptedExit};
  }
  if (res.mapped == 0) {
    throw InputError(
        "no frame of " + dataset.dir + " could be mapped (first problem: " +
        (res.failed.empty() ? std::string("the dataset has no frames") : res.failed[0].reason) +
        ")");
  }
  const map::GridMap& m = builder->map();
  m.save((out / "map.gwm").string());
  map::write_octree((out / "map.bt").string(), m);
  map::write_occupied_pcd((out / "occupied.pcd").string(), m);
  const GridSpec g = m.bounds();
  stereo::write_image((out / "slices" / "top.png").string(), map::map_slice(m, 2, g.size.z() / 2));
  stereo::write_image((out / "slices" / "side.png").string(), map::map_slice(m, 1, g.size.y() / 2));
  stereo::write_image((out / "slices" / "front.png").string(),
                      map::map_slice(m, 0, g.size.x() / 2));
  nlohmann::json outputs = {"map.gwm",        "map.bt",          "occupied.pcd",
                            "slices/top.png", "slices/side.png", "slices/front.png"};
  if (first_view) {
    // The paper's Fig. 6: the first frame's labels (III-C) on their own, drawn as slices, over
    // the map's box (dense) or the box of the first view's band (sparse).
    GridSpec lg = g;
    if (m.layout() == map::MapLayout::kSparse) {
      map::SparseGridMap one(m.resolution(), m.options(), builder->options().sparse);
      one.integrate(*first_view);
      lg = one.bounds();
    }
    if (lg.cell_count() > 0 && lg.cell_count() <= DenseGridMap::kMaxCells / 4) {
      std::vector<map::FrameLabel> labels;
      DenseGridMap::label_frame(lg, *first_view, m.options().tolerance_m, &labels);
      map::CellKey at;
      const Eigen::Vector3d eye = first_view->X_WC.translation();
      const int k = lg.key_of(Eigen::Vector3d(lg.origin.x(), lg.origin.y(), eye.z()), &at)
                        ? at.k
                        : lg.size.z() / 2;
      const int j = lg.key_of(Eigen::Vector3d(lg.origin.x(), eye.y(), lg.origin.z()), &at)
                        ? at.j
                        : lg.size.y() / 2;
      stereo::write_image((out / "slices" / "labels_top.png").string(),
                          map::frame_label_slice(lg, labels, 2, k));
      stereo::write_image((out / "slices" / "labels_side.png").string(),
                          map::frame_label_slice(lg, labels, 1, j));
      outputs.push_back("slices/labels_top.png");
      outputs.push_back("slices/labels_side.png");
    }
  }
  const map::MapStats s = m.stats();
  nlohmann::json failed = nlohmann::json::array();
  for (const map::FrameFailure& f : res.failed)
    failed.push_back({{"frame", f.frame}, {"reason", f.reason}});
  nlohmann::json summary = {
      {"dataset", dataset.dir},
      {"dataset_format", stereo::dataset_format_name(dataset.format)},
      {"world_from_first_camera", matrix_json(dataset.world_from_first_camera)},
      {"world_frame", dataset.world_frame},
      {"poses_source", dataset.poses_source},
      {"frames", res.mapped},
      {"frames_total", dataset.size()},
      {"interrupted", res.interrupted},
      {"frames_failed", failed},
      {"frames_in_map", m.frames()},
      {"source", a.true_depth ? "true depth" : "stereo"},
      {"layout", map::map_layout_name(m.layout())},
      {"resolution", m.resolution()},
      {"grid", grid_json(g)},
      {"cells", s.cells},
      {"occupied_cells", s.occupied},
      {"free_cells", s.free},
      {"observed_cells", s.observed},
      {"hidden_cells", s.hidden},
      {"unknown_cells", s.unknown},
      {"out_of_view_cells", s.out_of_view},
      {"p_thd", m.options().p_thd_pct},
      {"band", {m.options().band_near_m, m.options().band_far_m}},
      {"band_rule", st.band_rule},
      {"depth_range", {st.run.stereo.depth_near_m, st.run.stereo.depth_far_m}},
      {"depth_range_rule", st.depth_rule},
      {"bytes_per_cell", 4},
      {"memory_bytes", m.memory_bytes()},
      {"peak_rss_bytes", peak_rss_bytes()},
      {"ms_per_frame_median", median(res.total_ms)},
      {"depth_ms_median", median(res.depth_ms)},
      {"map_ms_median", median(builder->map_ms())},
      {"outputs", outputs}};
  if (dataset.format == stereo::DatasetFormat::kEuroc)
    summary["pose_gap_max_s"] = dataset.pose_gap_max_s;
  if (m.layout() == map::MapLayout::kSparse)
    summary["blocks"] = dynamic_cast<const map::SparseGridMap&>(m).block_count();
  if (map::OctoMapLayer* octo = builder->octomap()) {
    write_file_atomically((out / "octomap.bt").string(),
                          [&](const std::string& tmp) { return octo->tree().writeBinary(tmp); });
    const map::Agreement ag = map::compare_maps(
        g, map::occupancy_of(m), [&](const Eigen::Vector3d& p) { return octo->occupancy_at(p); });
    summary["octomap_ms_median"] = median(builder->octomap_ms());
    summary["octomap_agreement"] = {{"occupied_jaccard", ag.occupied_jaccard},
                                    {"known_agreement", ag.known_agreement}};
    summary["outputs"].push_back("octomap.bt");
  }
  // The figures: the map as cells, and slices at the camera's height and along its path.
  nlohmann::json figures = nlohmann::json::array(), figure_failures = nlohmann::json::array();
  if (!a.no_figures) {
    const std::string dir = (out / "figures").string();
    const Eigen::Vector3d eye = dataset.world_from_first_camera.translation();
    for (const auto& [name, make] :
         std::vector<std::pair<std::string, std::function<report::Figure()>>>{
             {"map_cells", [&] { return report::plot_map_cells(m, dir, "map_cells"); }},
             {"map_slices", [&] {
                return report::plot_map_slices(m, dir, "map_slices", {0.3, eye.z()}, eye.y());
              }}}) {
      try {
        figures.push_back("figures/" + make().stem + ".png");
      } catch (const std::exception& e) {
        figure_failures.push_back(name + ": " + e.what());
        say("gridwalk map: " + label + ": not made: " + name + ": " + e.what());
      }
    }
  }
  summary["figures"] = figures;
  summary["figure_failures"] = figure_failures;
  for (const auto& [k, v] : extra.items()) summary[k] = v;
  write_json((out / "summary.json").string(), summary);
  progress.finish();
  const int code = res.interrupted ? kInterruptedExit : figure_failures.empty() ? 0 : 1;
  return {summary, code};
}

// Folder names for a batch's datasets: the last folder's name, with parents prefixed (joined by
// '_') until every name is unique.
std::vector<std::string> unique_names(const std::vector<std::string>& dirs) {
  std::vector<std::vector<std::string>> parts;
  for (const std::string& d : dirs) {
    std::vector<std::string> p;
    for (const auto& e : fs::weakly_canonical(fs::absolute(d))) {
      const std::string s = e.string();
      if (!s.empty() && s != "/") p.push_back(s);
    }
    parts.push_back(p);
  }
  std::vector<std::size_t> depth(dirs.size(), 1);
  auto name = [&](std::size_t i) {
    std::string n;
    const auto& p = parts[i];
    for (std::size_t k = p.size() - std::min(depth[i], p.size()); k < p.size(); ++k)
      n += (n.empty() ? "" : "_") + p[k];
    return n.empty() ? std::string("dataset") : n;
  };
  for (int round = 0; round < 64; ++round) {
    std::vector<std::string> now;
    for (std::size_t i = 0; i < dirs.size(); ++i) now.push_back(name(i));
    bool changed = false;
    for (std::size_t i = 0; i < dirs.size(); ++i) {
      const bool shared = std::count(now.begin(), now.end(), now[i]) > 1;
      if (shared && depth[i] < parts[i].size()) {
        ++depth[i];
        changed = true;
      }
    }
    if (!changed) break;
  }
  std::vector<std::string> out;
  for (std::size_t i = 0; i < dirs.size(); ++i) {
    std::string n = name(i);
    int copy = 2;
    while (std::find(out.begin(), out.end(), n) != out.end())
      n = name(i) + "_" + std::to_string(copy++);
    out.push_back(n);
  }
  return out;
}

stereo::DatasetOptions dataset_options(const MapArgs& a) {
  stereo::DatasetOptions o;
  o.poses_path = a.poses;
  if (a.poses_frame == "first-camera")
    o.poses_frame = stereo::PosesFrame::kFirstCamera;
  else if (a.poses_frame != "dataset")
    throw InputError("--poses-frame = " + a.poses_frame + " (expected dataset or first-camera)");
  if (a.camera_height != "auto") {
    o.fit_ground = false;
    char* end = nullptr;
    o.kitti_camera_height_m = std::strtod(a.camera_height.c_str(), &end);
    if (end == a.camera_height.c_str() || *end != '\0' || !std::isfinite(o.kitti_camera_height_m))
      throw InputError("--camera-height = " + a.camera_height + " (expected metres or auto)");
  }
  o.max_pose_gap_s = a.max_pose_gap;
  o.validate();
  return o;
}

// The dataset as the options want it: its own poses or a file's, or (--odometry) the poses the
// stereo odometry estimates from its images, written to out_dir with their summary in `info`.
stereo::StereoDataset open_for_map(const MapArgs& a, const std::string& dir,
                                   const std::string& out_dir, const std::string& label,
                                   nlohmann::json* info) {
  if (!a.odometry) return stereo::open_dataset(dir, dataset_options(a));
  stereo::DatasetOptions o = dataset_options(a);
  o.require_poses = false;
  stereo::StereoDataset d = stereo::open_dataset(dir, o);
  if (d.size() == 0) throw InputError("dataset " + dir + " has no frames");
  odometry::OdometryOptions vo;
  vo.threads = a.threads;
  Progress progress("odometry " + label, d.size());
  const odometry::DatasetOdometry r = odometry::run_odometry(
      d, vo, [&](std::size_t done, std::size_t) { progress.update(done); },
      [] { return interrupted(); });
  if (r.frames.size() < d.size())
    throw InputError("odometry of " + dir + " interrupted after " +
                     std::to_string(r.frames.size()) + " frames");
  std::vector<Eigen::Isometry3d> estimate;
  for (const odometry::OdometryFrame& f : r.frames) estimate.push_back(f.X_0C);
  odometry::TrajectoryErrors errors;
  *info = odometry_summary(d, r, estimate, &errors);
  make_folder("--out", out_dir);
  write_odometry_poses(d, r, out_dir);
  (*info)["outputs"] = {"poses_kitti.txt", "poses.tum"};
  stereo::set_first_camera_poses(&d, estimate, "stereo odometry", o);
  return d;
}

// Every option checked before any dataset is read or any file written.
void check_map_args(const MapArgs& a) {
  FieldErrors e;
  if (a.datasets.empty()) e.add("--dataset", "none", "at least one dataset folder");
  if (a.jobs < 1 || a.jobs > 64) e.add("--jobs", std::to_string(a.jobs), "1 to 64");
  if (a.threads < 1 || a.threads > 256) e.add("--threads", std::to_string(a.threads), "1 to 256");
  if (a.checkpoint < 0) e.add("--checkpoint", std::to_string(a.checkpoint), ">= 0");
  if (a.window < 3 || a.window % 2 == 0)
    e.add("--window", std::to_string(a.window), "an odd number >= 3");
  if (a.odometry && !a.poses.empty()) e.add("--odometry", "with --poses", "one of the two");
  if (a.odometry && !a.resume.empty()) e.add("--odometry", "with --resume", "one of the two");
  if (a.poses_frame != "dataset" && a.poses_frame != "first-camera")
    e.add("--poses-frame", a.poses_frame, "dataset or first-camera");
  e.throw_if_any("bad options");
  const double resolution = resolution_given(a);
  if (a.band != "auto") {
    map::MapOptions o;
    parse_pair("--band", a.band, &o.band_near_m, &o.band_far_m);
    o.p_thd_pct = a.p_thd;
    o.validate();
  } else {
    map::MapOptions o;
    o.p_thd_pct = a.p_thd;
    o.validate();
  }
  if (a.depth_range != "auto") {
    double n = 0, f = 0;
    parse_pair("--depth-range", a.depth_range, &n, &f);
    if (!(n > 0) || !(f > n))
      throw InputError("--depth-range = " + a.depth_range + " (expected 0 < near < far)");
  }
  Eigen::Vector3d lo, hi;
  if (!a.grid.empty()) {
    map::parse_bounds("--grid", a.grid, &lo, &hi);
    GridSpec::from_bounds(lo, hi, resolution > 0 ? resolution : 0.02)
        .validate(DenseGridMap::kMaxCells);
  }
  if (!a.clip.empty()) parse_box("--clip", a.clip, &lo, &hi);
  if (!a.grid.empty() && !a.clip.empty())
    throw InputError(
        "--grid and --clip: give one (--grid: the paper's dense box; --clip: a box "
        "the sparse map stays in)");
  map::SparseMapOptions so;
  so.block_edge = a.block_edge;
  so.validate();
  dataset_options(a);
}

int run_map(const MapArgs& a) {
  check_map_args(a);
  // The datasets: each folder given, or the datasets inside it.
  struct Entry {
    std::string dir, error;
  };
  std::vector<Entry> entries;
  for (const std::string& d : a.datasets) {
    std::error_code ec;
    if (stereo::is_dataset_folder(d) || !fs::is_directory(d, ec)) {
      entries.push_back({d, ""});
      continue;
    }
    const std::vector<std::string> inside = stereo::find_datasets(d);
    if (inside.empty()) entries.push_back({d, ""});  // its error comes when it is opened
    for (const std::string& s : inside) entries.push_back({s, ""});
  }
  const bool batch = entries.size() > 1;
  if (!batch) {
    nlohmann::json info;
    const stereo::StereoDataset dataset = open_for_map(a, entries[0].dir, a.out, "", &info);
    nlohmann::json extra = nlohmann::json::object();
    if (a.odometry) extra["odometry"] = info;
    const auto [summary, code] = map_one(a, dataset, a.out, "map", extra);
    if (code != kInterruptedExit || summary.value("frames", 0) > 0) print_json(summary);
    return code;
  }
  for (const char* o : {"--resume", "--first-frame", "--poses"}) {
    const bool given = (std::string(o) == "--resume" && !a.resume.empty()) ||
                       (std::string(o) == "--first-frame" && a.first_frame != 0) ||
                       (std::string(o) == "--poses" && !a.poses.empty());
    if (given)
      throw InputError(std::string(o) + " goes with one dataset; " +
                       std::to_string(entries.size()) + " were given");
  }
  std::vector<std::string> dirs;
  for (const Entry& e : entries) dirs.push_back(e.dir);
  const std::vector<std::string> names = unique_names(dirs);
  make_folder("--out", a.out);
  std::vector<nlohmann::json> results(entries.size());
  std::vector<int> codes(entries.size(), 0);
  std::atomic<std::size_t> next{0};
  auto worker = [&] {
    for (std::size_t i = next++; i < entries.size(); i = next++) {
      const std::string out = (fs::path(a.out) / names[i]).string();
      nlohmann::json r = {{"dataset", entries[i].dir}, {"name", names[i]}, {"out", names[i]}};
      if (interrupted()) {
        r["status"] = "not started";
        codes[i] = kInterruptedExit;
        results[i] = r;
        continue;
      }
      try {
        nlohmann::json info;
        const stereo::StereoDataset d = open_for_map(a, entries[i].dir, out, names[i], &info);
        r["dataset_format"] = stereo::dataset_format_name(d.format);
        nlohmann::json extra = nlohmann::json::object();
        if (a.odometry) extra["odometry"] = info;
        const auto [summary, code] = map_one(a, d, out, "map " + names[i], extra);
        codes[i] = code;
        r["status"] = code == kInterruptedExit ? "interrupted" : "mapped";
        r["frames"] = summary.value("frames", 0);
        r["frames_total"] = summary.value("frames_total", 0);
        r["frames_failed"] =
            summary.contains("frames_failed") ? summary["frames_failed"].size() : 0;
        r["occupied_cells"] = summary.value("occupied_cells", 0);
        r["memory_bytes"] = summary.value("memory_bytes", 0);
        r["ms_per_frame_median"] = summary.value("ms_per_frame_median", 0.0);
        if (!summary.value("figure_failures", nlohmann::json::array()).empty())
          r["figure_failures"] = summary["figure_failures"];
      } catch (const InputError& e) {
        codes[i] = 2;
        r["status"] = "failed";
        r["reason"] = e.what();
        say("gridwalk map: " + names[i] + ": failed: " + e.what());
      } catch (const std::exception& e) {
        codes[i] = 1;
        r["status"] = "failed";
        r["reason"] = std::string("internal error: ") + e.what();
        say("gridwalk map: " + names[i] + ": internal error: " + e.what());
      }
      results[i] = r;
    }
  };
  const int jobs = std::min<int>(a.jobs, static_cast<int>(entries.size()));
  std::vector<std::thread> pool;
  for (int t = 1; t < jobs; ++t) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();
  int failed = 0, code = 0;
  for (const int c : codes) {
    failed += c == 2 || c == 1;
    if (c == kInterruptedExit) code = kInterruptedExit;
  }
  if (code == 0) {
    for (const int c : codes) code = std::max(code, c == 2 ? 2 : c == 1 ? 1 : 0);
    if (failed > 0) code = 2;
  }
  nlohmann::json batch_json = {{"datasets", results},
                               {"mapped", static_cast<int>(entries.size()) - failed},
                               {"failed", failed},
                               {"jobs", jobs},
                               {"peak_rss_bytes", peak_rss_bytes()}};
  write_json((fs::path(a.out) / "batch.json").string(), batch_json);
  print_json(batch_json);
  return code;
}

// --- gridwalk compare ----------------------------------------------------------------------
struct LoadedMap {
  std::unique_ptr<map::GridMap> dense;  // either layout
  std::optional<map::OctoMapLayer> octo;
  map::OccupancyAt at() const {
    if (dense) return map::occupancy_of(*dense);
    const map::OctoMapLayer* o = &*octo;
    return [o](const Eigen::Vector3d& p) { return o->occupancy_at(p); };
  }
};

LoadedMap load_any_map(const std::string& path) {
  LoadedMap m;
  const std::string ext = fs::path(path).extension().string();
  if (ext == ".bt" || ext == ".ot")
    m.octo.emplace(map::OctoMapLayer::load(path));
  else
    m.dense = map::load_grid_map(path);
  return m;
}

nlohmann::json score_json(const map::SurfaceScore& s) {
  return {{"occupied_cells", s.occupied},
          {"correct_cells", s.correct},
          {"precision", s.precision},
          {"surface_cells_known", s.surface_known},
          {"surface_cells_found", s.surface_found},
          {"recall", s.recall},
          {"occupied_min", {s.occupied_min.x(), s.occupied_min.y(), s.occupied_min.z()}},
          {"occupied_max", {s.occupied_max.x(), s.occupied_max.y(), s.occupied_max.z()}}};
}

int run_compare(const std::string& a_path, const std::string& b_path, const std::string& truth,
                int tolerance_cells) {
  const LoadedMap a = load_any_map(a_path), b = load_any_map(b_path);
  GridSpec g;
  if (a.dense) {
    g = a.dense->bounds();
  } else if (b.dense) {
    g = b.dense->bounds();
  } else {  // two octrees: the cells of A's known bounding box
    double x0, y0, z0, x1, y1, z1;
    a.octo->tree().getMetricMin(x0, y0, z0);
    a.octo->tree().getMetricMax(x1, y1, z1);
    const double r = a.octo->tree().getResolution();
    g = GridSpec::from_bounds(Eigen::Vector3d(x0 + r / 2, y0 + r / 2, z0 + r / 2),
                              Eigen::Vector3d(x1 - r / 2, y1 - r / 2, z1 - r / 2), r);
    g.validate(DenseGridMap::kMaxCells);
  }
  const map::Agreement ag = map::compare_maps(g, a.at(), b.at());
  static const char* kNames[3] = {"unknown", "free", "occupied"};
  nlohmann::json counts;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j)
      counts[std::string("a_") + kNames[i] + "_b_" + kNames[j]] = ag.counts[i][j];
  }
  nlohmann::json out = {{"a", a_path},
                        {"b", b_path},
                        {"grid", grid_json(g)},
                        {"occupied_jaccard", ag.occupied_jaccard},
                        {"known_agreement", ag.known_agreement},
                        {"counts", counts}};
  if (!truth.empty()) {
    const sim::Scene scene = sim::load_scene(truth);
    auto distance = [&scene](const Eigen::Vector3d& p) { return scene.surface_distance(p); };
    out["tolerance_cells"] = tolerance_cells;
    out["a_vs_truth"] = score_json(map::score_surfaces(g, a.at(), distance, tolerance_cells));
    out["b_vs_truth"] = score_json(map::score_surfaces(g, b.at(), distance, tolerance_cells));
  }
  print_json(out);
  return 0;
}

// --- gridwalk bench map --------------------------------------------------------------------
struct BenchMapArgs {
  int runs = 10, octomap_runs = 3, threads = 1;
  double resolution = 0.02;
  int width = 616, height = 472;
};

int run_bench_map(const BenchMapArgs& a) {
  const int runs = a.runs, octomap_runs = a.octomap_runs, threads = a.threads;
  if (runs < 1) throw InputError("--runs = " + std::to_string(runs) + " (expected >= 1)");
  if (octomap_runs < 1)
    throw InputError("--octomap-runs = " + std::to_string(octomap_runs) + " (expected >= 1)");
  // The paper's Fig. 6 setting: the gate scene, one 616 x 472 frame, map space 2.5-7.5 m deep,
  // 2 m wide, 2 m high from 0.5 m under the floor, 2 cm cells; the range from 1 m to 10 m.
  sim::CameraModel cam;
  cam.width_px = a.width;
  cam.height_px = a.height;
  const sim::Renderer renderer(sim::paper_gate_scene(), cam);
  const sim::RenderedFrame f =
      renderer.render_stereo(sim::camera_pose(Eigen::Vector3d(0, 0, 1.3), 0.0, 0.05), 0);
  map::DepthFrame frame;
  frame.depth_m = f.depth_m;
  frame.camera = cam.calibration().rectified_geometry().left;
  frame.X_WC = sim::camera_pose(Eigen::Vector3d(0, 0, 1.3), 0.0, 0.05);
  const GridSpec g = GridSpec::from_bounds(Eigen::Vector3d(2.5, -1.0, -0.5),
                                           Eigen::Vector3d(7.5, 1.0, 1.5), a.resolution);
  map::MapOptions o;
  o.band_near_m = 1.0;
  o.band_far_m = 10.0;
  o.threads = threads;
  // One layout's figures: the median time of an update of the same frame, per labelled cell,
  // and the bytes the map holds per cell in view (not OutOfView).
  auto measure = [&](map::GridMap& m) {
    m.integrate(frame);  // warm-up (and the sparse map's allocation)
    std::vector<double> t;
    for (int r = 0; r < runs; ++r) {
      const double t0 = now_s();
      m.integrate(frame);
      t.push_back(1000 * (now_s() - t0));
    }
    const map::MapStats s = m.stats();
    const double ms = median(t);
    const std::int64_t in_view = s.cells - s.out_of_view;
    return nlohmann::json{
        {"layout", map::map_layout_name(m.layout())},
        {"ms_median", ms},
        {"labelled_cells", m.last_updated_cells()},
        {"ns_per_updated_cell",
         ms * 1e6 / static_cast<double>(std::max<std::int64_t>(1, m.last_updated_cells()))},
        {"stored_cells", s.cells},
        {"cells_in_view", in_view},
        {"memory_bytes", m.memory_bytes()},
        {"bytes_per_observed_cell", static_cast<double>(m.memory_bytes()) /
                                        static_cast<double>(std::max<std::int64_t>(1, in_view))}};
  };
  DenseGridMap dense(g, o);
  nlohmann::json layouts = nlohmann::json::array();
  layouts.push_back(measure(dense));
  layouts.back()["name"] = "dense, the paper's box";
  const double md = layouts.back()["ms_median"].get<double>();
  for (const int edge : {8, 16}) {
    map::SparseMapOptions so;
    so.block_edge = edge;
    so.clip_min = g.min_corner();
    so.clip_max = g.max_corner();
    map::SparseGridMap clipped(g.resolution, o, so);
    layouts.push_back(measure(clipped));
    layouts.back()["name"] = "sparse " + std::to_string(edge) + "^3, clipped to the paper's box";
    layouts.back()["block_edge"] = edge;
    so.clip_min.setConstant(-1e9);
    so.clip_max.setConstant(1e9);
    map::SparseGridMap open(g.resolution, o, so);
    layouts.push_back(measure(open));
    layouts.back()["name"] = "sparse " + std::to_string(edge) + "^3, the whole frustum 1-10 m";
    layouts.back()["block_edge"] = edge;
  }
  std::vector<double> t_octo;
  std::size_t points = 0;
  for (int r = 0; r < octomap_runs; ++r) {
    map::OctoMapLayer octo(g.resolution, o.band_far_m,
                           /*discretize=*/false);  // insertPointCloud's defaults
    const double t0 = now_s();
    octo.insert(frame, o.band_near_m);
    t_octo.push_back(1000 * (now_s() - t0));
    points = octo.tree().size();
  }
  const double mo = median(t_octo);
  print_json(
      {{"cells", g.cell_count()},
       {"grid", grid_json(g)},
       {"image", {cam.width_px, cam.height_px}},
       {"threads", threads},
       {"runs", runs},
       {"octomap_runs", octomap_runs},
       {"gridwalk_ms_median", md},
       {"ns_per_cell", md * 1e6 / static_cast<double>(g.cell_count())},
       {"layouts", layouts},
       {"octomap_ms_median", mo},
       {"octomap_nodes", points},
       {"octomap_settings", "insertPointCloud(maxrange 10 m, lazy_eval false, discretize false)"},
       {"speedup_vs_octomap", mo / md},
       {"bytes_per_cell", dense.bytes_per_cell()}});
  return 0;
}

}  // namespace

void add_map_commands(CLI::App& app, CLI::App* bench) {
  {
    auto a = std::make_shared<RenderArgs>();
    CLI::App* sub =
        app.add_subcommand("render", "render a stereo dataset of a scene from camera poses");
    sub->add_option("--scene", a->scene, "scene YAML (boxes, gates)")->required();
    sub->add_option("--poses", a->poses,
                    "TUM poses of the left camera (x right, y down, z forward)")
        ->required();
    sub->add_option("--out", a->out, "dataset folder to write")->required();
    sub->add_option("--width", a->camera.width_px, "image width [px]")->capture_default_str();
    sub->add_option("--height", a->camera.height_px, "image height [px]")->capture_default_str();
    sub->add_option("--vfov", a->camera.vfov_deg, "vertical field of view [deg]")
        ->capture_default_str();
    sub->add_option("--baseline", a->camera.baseline_m, "stereo baseline [m]")
        ->capture_default_str();
    sub->add_option("--noise", a->render.noise_sigma, "image noise sigma [grey levels]")
        ->capture_default_str();
    sub->add_option("--seed", a->render.noise_seed, "noise seed")->capture_default_str();
    sub->add_option("--threads", a->render.threads, "render threads")->capture_default_str();
    set_command(sub, [a] { return run_render(*a); });
  }
  {
    auto a = std::make_shared<MapArgs>();
    CLI::App* sub = app.add_subcommand(
        "map",
        "stereo on every frame of a dataset (gridwalk, KITTI odometry or EuRoC layout), "
        "accumulated into the paper's 3D grid map");
    sub->add_option("--dataset", a->datasets,
                    "dataset folder, as it is: gridwalk (calib.yaml, poses.txt, left/, right/), "
                    "KITTI odometry (sequences/NN: image_0/, image_1/, calib.txt) or EuRoC "
                    "(mav0/cam0, mav0/cam1); several, or a folder of them, map each into OUT/NAME/")
        ->required();
    sub->add_option("--out", a->out, "output folder")->required();
    sub->add_option("--poses", a->poses,
                    "poses instead of the dataset's own: TUM lines or KITTI rows (KITTI: the left "
                    "camera in the first one's frame; EuRoC: TUM, the body in the world)");
    sub->add_option("--poses-frame", a->poses_frame,
                    "dataset: --poses in the layout's convention; first-camera: the left camera in "
                    "the first one's frame, a pose a frame (what gridwalk odometry writes), the "
                    "world's floor fitted to the first pair")
        ->capture_default_str();
    sub->add_flag("--odometry", a->odometry,
                  "estimate the poses from the images (stereo odometry, as gridwalk odometry) and "
                  "map with them; OUT also holds poses_kitti.txt and poses.tum");
    sub->add_option("--resolution", a->resolution,
                    "cell size [m]; auto: 0.05 for KITTI, 0.02 otherwise")
        ->capture_default_str();
    sub->add_option("--p-thd", a->p_thd, "occupied when CNT_o / (CNT_o + CNT_v) >= p_thd [%]")
        ->capture_default_str();
    sub->add_option("--band", a->band,
                    "accumulate cells at camera depths near:far [m]; auto: 2:4 for the gridwalk "
                    "layout (the paper's), else from the rig (far: depth noise of one cell)")
        ->capture_default_str();
    sub->add_option("--grid", a->grid,
                    "the paper's fixed box xmin:xmax,ymin:ymax,zmin:zmax [m], world frame (dense "
                    "layout); without it the map grows with what the views reach (sparse blocks)");
    sub->add_option("--clip", a->clip,
                    "sparse map only: keep cells inside xmin:xmax,ymin:ymax,zmin:zmax [m] (a side "
                    "may be left open, e.g. ':,:,-1:4')");
    sub->add_option("--block-edge", a->block_edge, "sparse map: cells along a block's edge")
        ->capture_default_str();
    sub->add_option("--resume", a->resume,
                    "continue accumulating into this map file (its layout, grid and band)");
    sub->add_flag("--no-figures", a->no_figures, "write the maps only (no figures/)");
    sub->add_option("--checkpoint", a->checkpoint,
                    "also save OUT/map.gwm after every N-th frame of the dataset, so that a killed "
                    "run goes on from there (--resume OUT/map.gwm --first-frame N*k)")
        ->capture_default_str();
    sub->add_option("--first-frame", a->first_frame,
                    "start at this frame of the dataset (with --resume after a killed run)")
        ->capture_default_str();
    sub->add_flag("--octomap", a->octomap,
                  "also build an OctoMap from the same range data and compare");
    sub->add_flag("--true-depth", a->true_depth, "map the dataset's true depth instead of stereo");
    sub->add_option("--window", a->window, "stereo window [px]")->capture_default_str();
    sub->add_option("--depth-range", a->depth_range,
                    "stereo searches depths near:far [m]; auto: 1:10 for the gridwalk layout (the "
                    "paper's), else half the band's near end to 2.5 times its far end")
        ->capture_default_str();
    sub->add_option("--threads", a->threads, "threads for stereo and the map (per dataset)")
        ->capture_default_str();
    sub->add_option("--jobs", a->jobs, "datasets mapped at once (batch)")->capture_default_str();
    sub->add_option("--camera-height", a->camera_height,
                    "KITTI: the first left camera's height above the floor z = 0 [m], level; auto: "
                    "the floor plane fitted to the first pair")
        ->capture_default_str();
    sub->add_option(
           "--max-pose-gap", a->max_pose_gap,
           "EuRoC: frames further than this from every ground-truth stamp have no pose [s]")
        ->capture_default_str();
    set_command(sub, [a] { return run_map(*a); });
  }
  {
    auto a = std::make_shared<std::string>(), b = std::make_shared<std::string>(),
         truth = std::make_shared<std::string>();
    auto tolerance = std::make_shared<int>(1);
    CLI::App* sub = app.add_subcommand(
        "compare", "agreement of two maps (.gwm, .bt, .ot), and each against a scene");
    sub->add_option("A", *a, "first map")->required();
    sub->add_option("B", *b, "second map")->required();
    sub->add_option("--truth", *truth, "scene YAML: precision and recall of occupied cells");
    sub->add_option("--tolerance-cells", *tolerance,
                    "a cell is right within this many cells of a surface")
        ->capture_default_str();
    set_command(sub, [a, b, truth, tolerance] { return run_compare(*a, *b, *truth, *tolerance); });
  }
  {
    auto a = std::make_shared<BenchMapArgs>();
    CLI::App* sub = bench->add_subcommand(
        "map", "the dense map vs OctoMap on the paper's grid and one rendered frame");
    sub->add_option("--runs", a->runs, "timed runs of the dense map")->capture_default_str();
    sub->add_option("--octomap-runs", a->octomap_runs, "timed runs of OctoMap")
        ->capture_default_str();
    sub->add_option("--threads", a->threads, "dense map threads")->capture_default_str();
    sub->add_option("--resolution", a->resolution,
                    "cell size of the paper's map space [m] (scaling study)")
        ->capture_default_str();
    sub->add_option("--width", a->width, "image width [px] (scaling study)")->capture_default_str();
    sub->add_option("--height", a->height, "image height [px] (scaling study)")
        ->capture_default_str();
    set_command(sub, [a] { return run_bench_map(*a); });
  }
}

}  // namespace gridwalk::tools
