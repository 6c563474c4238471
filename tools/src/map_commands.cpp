// gridwalk render, map, compare and bench map.
#include <octomap/OcTree.h>

#include <cmath>
#include <filesystem>
#include <functional>
#include <iostream>
#include <memory>
#include <optional>

#include "cli_util.hpp"
#include "gridwalk/core/atomic_file.hpp"
#include "gridwalk/core/error.hpp"
#include "gridwalk/map/dense_map.hpp"
#include "gridwalk/map/map_compare.hpp"
#include "gridwalk/map/map_export.hpp"
#include "gridwalk/map/octomap_layer.hpp"
#include "gridwalk/map/stereo_depth.hpp"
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
  stereo::StereoDataset d;
  d.dir = a.out;
  Progress progress("render", poses.size());
  std::vector<double> ms;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const double t0 = now_s();
    const sim::RenderedFrame f = renderer.render_stereo(poses[i].X_WS, i);
    ms.push_back(1000 * (now_s() - t0));
    stereo::write_image(d.left_path(i), f.left);
    stereo::write_image(d.right_path(i), f.right);
    stereo::write_pfm(d.depth_path(i), f.depth_m);
    progress.update(i + 1);
  }
  stereo::save_calibration_yaml((fs::path(a.out) / "calib.yaml").string(), a.camera.calibration());
  write_tum((fs::path(a.out) / "poses.txt").string(), poses);
  write_bytes_atomically((fs::path(a.out) / "scene.yaml").string(), sim::format_scene(scene));
  print_json({{"frames", poses.size()},
              {"out", a.out},
              {"width", a.camera.width},
              {"height", a.camera.height},
              {"render_ms_median", median(ms)}});
  return 0;
}

// --- gridwalk map --------------------------------------------------------------------------
struct MapArgs {
  std::string dataset, out, grid = "2.5:7.5,-1:1,-0.5:1.5", band = "2:4", resume,
                            depth_range = "1:10";
  double resolution = 0.02, p_thd = 80;
  bool octomap = false, true_depth = false, no_figures = false;
  int window = 15, threads = 1;
  int checkpoint = 0;    // save map.gwm every this many mapped frames (0: at the end only)
  long first_frame = 0;  // start at this frame of the dataset (after a killed run)
};

int run_map(const MapArgs& a) {
  const stereo::StereoDataset dataset = stereo::open_dataset(a.dataset);
  map::MapOptions options;
  parse_pair("--band", a.band, &options.band_near_m, &options.band_far_m);
  options.p_thd_pct = a.p_thd;
  options.threads = a.threads;
  options.validate();
  std::optional<DenseGridMap> dense;
  if (!a.resume.empty()) {
    dense.emplace(DenseGridMap::load(a.resume));
    dense->set_p_thd(a.p_thd);
  } else {
    Eigen::Vector3d lo, hi;
    map::parse_bounds("--grid", a.grid, &lo, &hi);
    dense.emplace(GridSpec::from_bounds(lo, hi, a.resolution), options);
  }
  map::StereoDepthOptions so;
  parse_pair("--depth-range", a.depth_range, &so.depth_near_m, &so.depth_far_m);
  so.matcher.window = a.window;
  so.matcher.threads = a.threads;
  std::optional<map::StereoDepth> stereo_depth;
  if (!a.true_depth) stereo_depth.emplace(dataset.calibration, so);
  const map::PinholeCamera true_camera =
      map::pinhole_of(stereo::Rectifier(dataset.calibration).geometry());
  std::optional<map::OctoMapLayer> octo;
  if (a.octomap) octo.emplace(dense->spec().resolution, options.band_far_m);
  if (a.checkpoint < 0)
    throw InputError("--checkpoint = " + std::to_string(a.checkpoint) + " (expected >= 0)");
  if (a.first_frame < 0 ||
      (a.first_frame > 0 && a.first_frame >= static_cast<long>(dataset.size())))
    throw InputError("--first-frame = " + std::to_string(a.first_frame) + " (the dataset has " +
                     std::to_string(dataset.size()) + " frames)");
  make_folder("--out", a.out);
  make_folder("--out", (fs::path(a.out) / "slices").string());

  nlohmann::json failed = nlohmann::json::array();
  std::vector<double> total_ms, depth_ms, map_ms, octo_ms;
  Progress progress("map", dataset.size());
  std::size_t stopped_at = dataset.size();
  for (std::size_t i = static_cast<std::size_t>(a.first_frame); i < dataset.size(); ++i) {
    if (interrupted()) {
      stopped_at = i;
      std::cerr << "gridwalk map: interrupted after " << i << " of " << dataset.size()
                << " frames; writing what there is" << std::endl;
      break;
    }
    const double t0 = now_s();
    map::DepthFrame frame;
    try {
      if (a.true_depth) {
        frame.depth_m = stereo::read_pfm(dataset.depth_path(i));
        frame.camera = true_camera;
        frame.X_WC = dataset.poses[i].X_WS;
        if (frame.depth_m.cols != true_camera.width || frame.depth_m.rows != true_camera.height) {
          throw InputError(dataset.depth_path(i) + " is " + std::to_string(frame.depth_m.cols) +
                           "x" + std::to_string(frame.depth_m.rows) + "; the calibration is for " +
                           std::to_string(true_camera.width) + "x" +
                           std::to_string(true_camera.height));
        }
      } else {
        const cv::Mat1b left = stereo::read_grey_image(dataset.left_path(i));
        const cv::Mat1b right = stereo::read_grey_image(dataset.right_path(i));
        if (Status s = stereo_depth->compute(left, right, dataset.poses[i].X_WS, &frame); !s) {
          throw InputError(dataset.left_path(i) + ": " + s.message());
        }
      }
    } catch (const InputError& e) {
      failed.push_back({{"frame", i}, {"reason", e.what()}});
      std::cerr << "gridwalk map: skipping frame " << i << ": " << e.what() << std::endl;
      continue;
    }
    if (total_ms.empty()) {  // the paper's Fig. 6: one frame's labels (III-C), drawn as slices
      std::vector<map::FrameLabel> labels;
      const GridSpec& g = dense->spec();
      DenseGridMap::label_frame(g, frame, dense->options().tolerance_m, &labels);
      map::CellKey at;
      const Eigen::Vector3d eye = frame.X_WC.translation();
      const int k = g.key_of(Eigen::Vector3d(g.origin.x(), g.origin.y(), eye.z()), &at)
                        ? at.k
                        : g.size.z() / 2;
      const int j = g.key_of(Eigen::Vector3d(g.origin.x(), eye.y(), g.origin.z()), &at)
                        ? at.j
                        : g.size.y() / 2;
      stereo::write_image((fs::path(a.out) / "slices" / "labels_top.png").string(),
                          map::frame_label_slice(g, labels, 2, k));
      stereo::write_image((fs::path(a.out) / "slices" / "labels_side.png").string(),
                          map::frame_label_slice(g, labels, 1, j));
    }
    const double t1 = now_s();
    dense->integrate(frame);
    // A checkpoint survives even a killed run (written whole, then renamed); its frame count
    // says where to go on (--resume MAP --first-frame N).
    if (a.checkpoint > 0 && (i + 1) % static_cast<std::size_t>(a.checkpoint) == 0)
      dense->save((fs::path(a.out) / "map.gwm").string());
    const double t2 = now_s();
    if (octo) octo->insert(frame);
    const double t3 = now_s();
    depth_ms.push_back(1000 * (t1 - t0));
    map_ms.push_back(1000 * (t2 - t1));
    if (octo) octo_ms.push_back(1000 * (t3 - t2));
    total_ms.push_back(1000 * (t3 - t0));
    progress.update(i + 1, "depth " + std::to_string(static_cast<int>(depth_ms.back())) +
                               " ms, map " + std::to_string(static_cast<int>(map_ms.back())) +
                               " ms");
  }
  if (total_ms.empty() && stopped_at < dataset.size()) {
    std::cerr << "gridwalk map: interrupted before any frame was mapped; nothing written"
              << std::endl;
    return kInterruptedExit;
  }
  if (total_ms.empty()) {
    throw InputError("no frame of " + a.dataset + " could be mapped (first problem: " +
                     (failed.empty() ? std::string("the dataset has no frames")
                                     : failed[0]["reason"].get<std::string>()) +
                     ")");
  }
  const fs::path out(a.out);
  dense->save((out / "map.gwm").string());
  map::write_octree((out / "map.bt").string(), *dense);
  map::write_occupied_pcd((out / "occupied.pcd").string(), *dense);
  const GridSpec& g = dense->spec();
  stereo::write_image((out / "slices" / "top.png").string(),
                      map::map_slice(*dense, 2, g.size.z() / 2));
  stereo::write_image((out / "slices" / "side.png").string(),
                      map::map_slice(*dense, 1, g.size.y() / 2));
  stereo::write_image((out / "slices" / "front.png").string(),
                      map::map_slice(*dense, 0, g.size.x() / 2));
  const map::MapStats s = dense->stats();
  nlohmann::json summary = {
      {"dataset", a.dataset},
      {"frames", total_ms.size()},
      {"frames_total", dataset.size()},
      {"interrupted", stopped_at < dataset.size()},
      {"frames_failed", failed},
      {"frames_in_map", dense->frames()},
      {"source", a.true_depth ? "true depth" : "stereo"},
      {"grid", grid_json(g)},
      {"cells", s.cells},
      {"occupied_cells", s.occupied},
      {"free_cells", s.free},
      {"observed_cells", s.observed},
      {"hidden_cells", s.hidden},
      {"unknown_cells", s.unknown},
      {"out_of_view_cells", s.out_of_view},
      {"p_thd", dense->options().p_thd_pct},
      {"band", {dense->options().band_near_m, dense->options().band_far_m}},
      {"bytes_per_cell", dense->bytes_per_cell()},
      {"ms_per_frame_median", median(total_ms)},
      {"depth_ms_median", median(depth_ms)},
      {"map_ms_median", median(map_ms)},
      {"outputs",
       {"map.gwm", "map.bt", "occupied.pcd", "slices/top.png", "slices/side.png",
        "slices/front.png", "slices/labels_top.png", "slices/labels_side.png"}}};
  if (octo) {
    octo->tree().writeBinary((out / "octomap.bt").string());
    const map::Agreement ag =
        map::compare_maps(g, map::occupancy_of(*dense),
                          [&](const Eigen::Vector3d& p) { return octo->occupancy_at(p); });
    summary["octomap_ms_median"] = median(octo_ms);
    summary["octomap_agreement"] = {{"occupied_jaccard", ag.occupied_jaccard},
                                    {"known_agreement", ag.known_agreement}};
    summary["outputs"].push_back("octomap.bt");
  }
  // The figures: the map as cells, and slices at the camera's height and along its path.
  nlohmann::json figures = nlohmann::json::array(), figure_failures = nlohmann::json::array();
  if (!a.no_figures) {
    const std::string dir = (out / "figures").string();
    const double eye_z = dataset.poses.empty() ? 0.5 : dataset.poses[0].X_WS.translation().z();
    const double eye_y = dataset.poses.empty() ? 0.0 : dataset.poses[0].X_WS.translation().y();
    for (const auto& [name, make] :
         std::vector<std::pair<std::string, std::function<report::Figure()>>>{
             {"map_cells", [&] { return report::plot_map_cells(*dense, dir, "map_cells"); }},
             {"map_slices", [&] {
                return report::plot_map_slices(*dense, dir, "map_slices", {0.3, eye_z}, eye_y);
              }}}) {
      try {
        figures.push_back("figures/" + make().stem + ".png");
      } catch (const std::exception& e) {
        figure_failures.push_back(name + ": " + e.what());
        std::cerr << "gridwalk map: not made: " << name << ": " << e.what() << std::endl;
      }
    }
  }
  summary["figures"] = figures;
  summary["figure_failures"] = figure_failures;
  write_json((out / "summary.json").string(), summary);
  progress.finish();
  print_json(summary);
  if (stopped_at < dataset.size()) return kInterruptedExit;
  return figure_failures.empty() ? 0 : 1;
}

// --- gridwalk compare ----------------------------------------------------------------------
struct LoadedMap {
  std::optional<DenseGridMap> dense;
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
    m.dense.emplace(DenseGridMap::load(path));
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
    g = a.dense->spec();
  } else if (b.dense) {
    g = b.dense->spec();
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
  cam.width = a.width;
  cam.height = a.height;
  const sim::Renderer renderer(sim::paper_gate_scene(), cam);
  const sim::RenderedFrame f =
      renderer.render_stereo(sim::camera_pose(Eigen::Vector3d(0, 0, 1.3), 0.0, 0.05), 0);
  map::DepthFrame frame;
  frame.depth_m = f.depth_m;
  frame.camera = map::pinhole_of(cam.calibration().rectified_geometry());
  frame.X_WC = sim::camera_pose(Eigen::Vector3d(0, 0, 1.3), 0.0, 0.05);
  const GridSpec g = GridSpec::from_bounds(Eigen::Vector3d(2.5, -1.0, -0.5),
                                           Eigen::Vector3d(7.5, 1.0, 1.5), a.resolution);
  map::MapOptions o;
  o.band_near_m = 1.0;
  o.band_far_m = 10.0;
  o.threads = threads;
  DenseGridMap dense(g, o);
  dense.integrate(frame);  // warm-up
  std::vector<double> t_dense, t_octo;
  for (int r = 0; r < runs; ++r) {
    const double t0 = now_s();
    dense.integrate(frame);
    t_dense.push_back(1000 * (now_s() - t0));
  }
  std::size_t points = 0;
  for (int r = 0; r < octomap_runs; ++r) {
    map::OctoMapLayer octo(g.resolution, o.band_far_m,
                           /*discretize=*/false);  // insertPointCloud's defaults
    const double t0 = now_s();
    octo.insert(frame, o.band_near_m);
    t_octo.push_back(1000 * (now_s() - t0));
    points = octo.tree().size();
  }
  const double md = median(t_dense), mo = median(t_octo);
  print_json(
      {{"cells", g.cell_count()},
       {"grid", grid_json(g)},
       {"image", {cam.width, cam.height}},
       {"threads", threads},
       {"runs", runs},
       {"octomap_runs", octomap_runs},
       {"gridwalk_ms_median", md},
       {"ns_per_cell", md * 1e6 / static_cast<double>(g.cell_count())},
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
    sub->add_option("--width", a->camera.width, "image width [px]")->capture_default_str();
    sub->add_option("--height", a->camera.height, "image height [px]")->capture_default_str();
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
        "map", "stereo on every frame of a dataset, accumulated into the paper's 3D grid map");
    sub->add_option("--dataset", a->dataset,
                    "dataset folder (calib.yaml, poses.txt, left/, right/)")
        ->required();
    sub->add_option("--out", a->out, "output folder")->required();
    sub->add_option("--resolution", a->resolution, "cell size [m]")->capture_default_str();
    sub->add_option("--p-thd", a->p_thd, "occupied when CNT_o / (CNT_o + CNT_v) >= p_thd [%]")
        ->capture_default_str();
    sub->add_option("--band", a->band, "accumulate cells at camera depths near:far [m]")
        ->capture_default_str();
    sub->add_option("--grid", a->grid, "map space xmin:xmax,ymin:ymax,zmin:zmax [m], world frame")
        ->capture_default_str();
    sub->add_option("--resume", a->resume,
                    "continue accumulating into this map file (its grid and band)");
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
    sub->add_option("--depth-range", a->depth_range, "stereo searches depths near:far [m]")
        ->capture_default_str();
    sub->add_option("--threads", a->threads, "threads for stereo and the map")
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
