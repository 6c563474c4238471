#include "gridwalk/stereo/dataset.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <sstream>

#include "gridwalk/core/atomic_file.hpp"
#include "gridwalk/core/error.hpp"
#include "gridwalk/core/pose_file.hpp"
#include "gridwalk/stereo/ground_plane.hpp"
#include "gridwalk/stereo/image_io.hpp"

namespace gridwalk::stereo {

namespace fs = std::filesystem;

namespace {

bool is_dir(const fs::path& p) {
  std::error_code ec;
  return fs::is_directory(p, ec);
}
bool is_file(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec);
}

std::string trim(std::string s) {
  s.erase(0, s.find_first_not_of(" \t\r\n"));
  s.erase(s.find_last_not_of(" \t\r\n") + 1);
  return s;
}

bool parse_number(const std::string& token, double* out) {
  const std::string t = trim(token);
  if (t.empty()) return false;
  char* end = nullptr;
  *out = std::strtod(t.c_str(), &end);
  return end != t.c_str() && *end == '\0' && std::isfinite(*out);
}

bool parse_integer(const std::string& token, long long* out) {
  const std::string t = trim(token);
  if (t.empty() || t.size() > 19) return false;
  char* end = nullptr;
  *out = std::strtoll(t.c_str(), &end, 10);
  return end != t.c_str() && *end == '\0';
}

// The pose file given with --poses, or "".
PoseFile read_given_poses(const DatasetOptions& o) { return read_pose_file(o.poses_path); }

// --- gridwalk ---------------------------------------------------------------------------------

void open_gridwalk(const fs::path& dir, const DatasetOptions& o, StereoDataset* d) {
  d->world_frame = "the poses' world";
  d->calibration = load_calibration((dir / "calib.yaml").string());
  std::vector<StampedPose> poses;
  if (!o.poses_path.empty()) {
    poses = read_given_poses(o).poses;
    d->poses_source = o.poses_path;
  } else if (o.require_poses || is_file(dir / "poses.txt")) {
    poses = read_tum((dir / "poses.txt").string());
    d->poses_source = (dir / "poses.txt").string();
  }
  std::size_t n = poses.size();
  if (poses.empty()) {  // no poses wanted: the frames on disk
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir / "left", ec))
      if (e.path().extension() == ".png") ++n;
  }
  for (std::size_t i = 0; i < n; ++i) {
    DatasetFrame f;
    f.left_path = (dir / "left" / (frame_name(i) + ".png")).string();
    f.right_path = (dir / "right" / (frame_name(i) + ".png")).string();
    f.depth_path = (dir / "depth" / (frame_name(i) + ".pfm")).string();
    if (i < poses.size()) {
      f.stamp_s = poses[i].stamp;
      f.has_pose = true;
      f.X_WL = poses[i].X_WS;
    } else {
      f.stamp_s = static_cast<double>(i);
      f.pose_note = "no pose";
    }
    d->frames.push_back(f);
  }
}

// --- KITTI ------------------------------------------------------------------------------------

std::vector<double> parse_kitti_times(const std::string& text, const std::string& source) {
  std::vector<double> t;
  std::istringstream in(text);
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (trim(line).empty()) continue;
    double v = 0;
    if (!parse_number(line, &v))
      throw InputError(source + " line " + std::to_string(number) + ": " + trim(line) +
                       " (expected a time in seconds)");
    t.push_back(v);
  }
  return t;
}

void open_kitti(const fs::path& dir, const DatasetOptions& o, StereoDataset* d) {
  std::vector<fs::path> lefts;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir / "image_0", ec))
    if (e.path().extension() == ".png") lefts.push_back(e.path());
  std::sort(lefts.begin(), lefts.end());
  if (lefts.empty()) throw InputError("KITTI sequence " + dir.string() + ": no PNG in image_0/");
  // The size of the images, from the first one (calib.txt does not say).
  const cv::Mat1b first = read_grey_image(lefts.front().string());
  const std::string calib = (dir / "calib.txt").string();
  d->calibration = parse_kitti_calibration(read_file(calib), calib, first.size());
  std::vector<double> times;
  if (is_file(dir / "times.txt")) {
    const std::string path = (dir / "times.txt").string();
    times = parse_kitti_times(read_file(path), path);
    if (times.size() < lefts.size())
      throw InputError(path + " has " + std::to_string(times.size()) + " times for " +
                       std::to_string(lefts.size()) + " frames in image_0/");
  }
  // Poses: the left camera in the first left camera's frame.
  std::vector<StampedPose> poses;
  const fs::path own =
      dir.parent_path().parent_path() / "poses" / (dir.filename().string() + ".txt");
  if (!o.poses_path.empty()) {
    poses = read_given_poses(o).poses;
    d->poses_source = o.poses_path;
  } else if (is_file(own)) {
    poses = read_pose_file(own.string()).poses;
    d->poses_source = own.string();
  } else if (o.require_poses) {
    throw InputError("KITTI sequence " + dir.string() + " has no poses: give --poses FILE (KITTI " +
                     "rows or TUM lines, the left camera in the first one's frame) or put them " +
                     "at " + own.string());
  }
  if (!poses.empty() && poses.size() < lefts.size()) {
    throw InputError(d->poses_source + " has " + std::to_string(poses.size()) + " poses for " +
                     std::to_string(lefts.size()) + " frames in " + (dir / "image_0").string());
  }
  std::string note;
  const Eigen::Isometry3d X_W_C0 =
      place_first_camera(d->calibration, lefts.front().string(),
                         (dir / "image_1" / lefts.front().filename()).string(), o, &note);
  d->world_frame = note;
  d->world_from_first_camera = X_W_C0;
  for (std::size_t i = 0; i < lefts.size(); ++i) {
    DatasetFrame f;
    f.left_path = lefts[i].string();
    f.right_path = (dir / "image_1" / lefts[i].filename()).string();
    f.stamp_s = times.empty() ? 0.1 * static_cast<double>(i) : times[i];
    if (i < poses.size()) {
      f.has_pose = true;
      f.X_WL = X_W_C0 * poses[i].X_WS;
    } else {
      f.pose_note = "no pose";
    }
    d->frames.push_back(f);
  }
}

// --- EuRoC ------------------------------------------------------------------------------------

fs::path euroc_root(const fs::path& dir) {
  if (is_dir(dir / "mav0" / "cam0")) return dir / "mav0";
  return dir;
}

void open_euroc(const fs::path& dir, const DatasetOptions& o, StereoDataset* d) {
  const fs::path root = euroc_root(dir);
  d->world_frame = "the poses' world (EuRoC: the Vicon frame, z up)";
  EurocCamera cam[2];
  std::vector<std::pair<long long, std::string>> list[2];
  for (int c = 0; c < 2; ++c) {
    const fs::path cdir = root / (c == 0 ? "cam0" : "cam1");
    const std::string sensor = (cdir / "sensor.yaml").string();
    cam[c] = parse_euroc_camera(read_file(sensor), sensor);
    const std::string csv = (cdir / "data.csv").string();
    list[c] = parse_euroc_image_list(read_file(csv), csv);
  }
  if (cam[0].size != cam[1].size) {
    throw InputError("EuRoC " + root.string() + ": cam0 is " + std::to_string(cam[0].size.width) +
                     "x" + std::to_string(cam[0].size.height) + ", cam1 " +
                     std::to_string(cam[1].size.width) + "x" + std::to_string(cam[1].size.height));
  }
  StereoCalibration& k = d->calibration;
  k.image_size = cam[0].size;
  k.K_left = cam[0].K;
  k.K_right = cam[1].K;
  k.D_left = cam[0].D;
  k.D_right = cam[1].D;
  // p_right = R p_left + T: the left camera's points in the right camera's frame.
  const Eigen::Isometry3d X_RL = cam[1].X_BS.inverse() * cam[0].X_BS;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) k.R(r, c) = X_RL.linear()(r, c);
    k.T[r] = X_RL.translation()[r];
  }
  k.rectified = false;
  if (!(std::abs(k.T[0]) > 1e-3))
    throw InputError("EuRoC " + root.string() + ": the cameras' T_BS put them " +
                     format_number(X_RL.translation().norm()) +
                     " m apart sideways (expected a horizontal baseline)");
  // Poses: the body in the world.
  std::vector<StampedPose> poses;
  const fs::path gt = root / "state_groundtruth_estimate0" / "data.csv";
  if (!o.poses_path.empty()) {
    const PoseFile pf = read_given_poses(o);
    if (pf.format != PoseFileFormat::kTum)
      throw InputError("--poses " + o.poses_path +
                       ": an EuRoC sequence takes TUM lines (the body in the world, with times), "
                       "not KITTI rows");
    poses = pf.poses;
    d->poses_source = o.poses_path;
  } else if (is_file(gt)) {
    poses = parse_euroc_groundtruth(read_file(gt.string()), gt.string());
    d->poses_source = gt.string();
  } else if (o.require_poses) {
    throw InputError("EuRoC sequence " + dir.string() + " has no poses: give --poses FILE (TUM " +
                     "lines, the body in the world) or put the ground truth at " + gt.string());
  }
  std::sort(poses.begin(), poses.end(),
            [](const StampedPose& a, const StampedPose& b) { return a.stamp < b.stamp; });
  std::map<long long, std::string> right;
  for (const auto& [t, name] : list[1]) right[t] = name;
  for (const auto& [t, name] : list[0]) {
    DatasetFrame f;
    f.stamp_s = static_cast<double>(t) * 1e-9;
    f.left_path = (root / "cam0" / "data" / name).string();
    const auto r = right.find(t);
    if (r == right.end()) {
      f.problem = "no cam1 image with stamp " + std::to_string(t) + " in " +
                  (root / "cam1" / "data.csv").string();
    } else {
      f.right_path = (root / "cam1" / "data" / r->second).string();
    }
    if (!poses.empty()) {
      const auto it = std::lower_bound(poses.begin(), poses.end(), f.stamp_s,
                                       [](const StampedPose& p, double s) { return p.stamp < s; });
      const StampedPose* best = nullptr;
      if (it != poses.end()) best = &*it;
      if (it != poses.begin() &&
          (!best || std::abs(std::prev(it)->stamp - f.stamp_s) < std::abs(best->stamp - f.stamp_s)))
        best = &*std::prev(it);
      const double gap = std::abs(best->stamp - f.stamp_s);
      if (gap <= o.max_pose_gap_s) {
        f.has_pose = true;
        f.X_WL = best->X_WS * cam[0].X_BS;
        d->pose_gap_max_s = std::max(d->pose_gap_max_s, gap);
      } else {
        f.pose_note = "the nearest pose in " + d->poses_source + " is " + format_number(gap) +
                      " s away (max " + format_number(o.max_pose_gap_s) + " s)";
      }
    } else {
      f.pose_note = "no pose";
    }
    d->frames.push_back(f);
  }
}

// YAML sequences of numbers.
std::vector<double> yaml_numbers(const YAML::Node& n, const std::string& key, std::size_t count,
                                 FieldErrors* e) {
  const YAML::Node v = n[key];
  std::vector<double> out;
  if (!v) {
    e->add(key, "missing", std::to_string(count) + " numbers");
    return out;
  }
  if (!v.IsSequence() || v.size() != count) {
    e->add(key, v.IsSequence() ? std::to_string(v.size()) + " values" : "not a list",
           std::to_string(count) + " numbers");
    return out;
  }
  for (std::size_t i = 0; i < count; ++i) {
    double x = 0;
    if (!v[i].IsScalar() || !parse_number(v[i].Scalar(), &x)) {
      e->add(key + "[" + std::to_string(i) + "]", v[i].IsScalar() ? v[i].Scalar() : "not a number",
             "a finite number");
      out.clear();
      return out;
    }
    out.push_back(x);
  }
  return out;
}

}  // namespace

const char* dataset_format_name(DatasetFormat f) {
  switch (f) {
    case DatasetFormat::kGridwalk:
      return "gridwalk";
    case DatasetFormat::kKitti:
      return "kitti";
    case DatasetFormat::kEuroc:
      return "euroc";
  }
  return "?";
}

void DatasetOptions::validate() const {
  FieldErrors e;
  if (!(max_pose_gap_s >= 0) || !std::isfinite(max_pose_gap_s))
    e.add("max pose gap", format_number(max_pose_gap_s), ">= 0 s");
  if (!std::isfinite(kitti_camera_height_m) || std::abs(kitti_camera_height_m) > 100)
    e.add("camera height", format_number(kitti_camera_height_m), "a height in metres");
  e.throw_if_any("bad dataset options");
}

Eigen::Matrix3d R_world_camera_forward() {
  Eigen::Matrix3d R;
  R << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  return R;
}

Eigen::Isometry3d place_first_camera(const StereoCalibration& calibration,
                                     const std::string& left_path, const std::string& right_path,
                                     const DatasetOptions& o, std::string* note) {
  Eigen::Isometry3d X_W_C0 = Eigen::Isometry3d::Identity();
  X_W_C0.linear() = R_world_camera_forward();
  X_W_C0.translation() = Eigen::Vector3d(0, 0, o.kitti_camera_height_m);
  *note = "the first left camera level, " + format_number(o.kitti_camera_height_m) +
          " m above the floor z = 0, looking along +x";
  if (!o.fit_ground) return X_W_C0;
  GroundPlane gp;
  Status s = Status::error("the first pair cannot be read");
  try {
    // Depths from where the disparity is an eighth of the image's width (at least 0.5 m).
    GroundPlaneOptions go;
    const StereoGeometry g = Rectifier(calibration).geometry();
    go.depth_near_m = std::max(0.5, g.left.fx_px * g.baseline_m / (0.125 * g.left.width_px));
    s = fit_ground_plane(calibration, read_grey_image(left_path), read_grey_image(right_path), go,
                         &gp);
  } catch (const InputError& e) {
    s = Status::error(e.what());
  }
  if (!s) {
    *note += " (no ground plane fitted: " + s.message() + ")";
    return X_W_C0;
  }
  char text[200];
  std::snprintf(text, sizeof(text),
                "floor z = 0 on the ground plane of frame 0 (%d stereo points): the first left "
                "camera %.3f m above it, pitch %.2f deg, roll %.2f deg",
                gp.inliers, gp.height_m, gp.pitch_deg, gp.roll_deg);
  *note = text;
  // The plane was fitted in the rectified camera; the raw left camera is R_rect_raw^T from it.
  const Rectifier rect(calibration);
  Eigen::Matrix3d R;
  for (int i = 0; i < 9; ++i) R(i / 3, i % 3) = rect.rotation().val[i];
  Eigen::Isometry3d X_rect_raw = Eigen::Isometry3d::Identity();
  X_rect_raw.linear() = R;
  return gp.X_WC * X_rect_raw;
}

void set_first_camera_poses(StereoDataset* d, const std::vector<Eigen::Isometry3d>& poses,
                            const std::string& source, const DatasetOptions& o) {
  if (poses.size() < d->frames.size())
    throw InputError(source + " has " + std::to_string(poses.size()) + " poses for " +
                     std::to_string(d->frames.size()) + " frames in " + d->dir);
  if (d->frames.empty()) return;
  std::string note;
  const Eigen::Isometry3d W0 =
      place_first_camera(d->calibration, d->frames[0].left_path, d->frames[0].right_path, o, &note);
  d->world_frame = note;
  d->poses_source = source;
  d->frames_with_pose = 0;
  d->pose_gap_max_s = 0;
  for (std::size_t i = 0; i < d->frames.size(); ++i) {
    d->frames[i].X_WL = W0 * poses[i];
    d->frames[i].has_pose = true;
    d->frames[i].pose_note.clear();
    ++d->frames_with_pose;
  }
  d->world_from_first_camera = d->frames[0].X_WL;
}

std::string frame_name(std::size_t frame) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%06zu", frame);
  return buf;
}

bool is_dataset_folder(const std::string& dir) {
  const fs::path d(dir);
  if (!is_dir(d)) return false;
  if (is_file(d / "calib.yaml") && (is_file(d / "poses.txt") || is_dir(d / "left"))) return true;
  if (is_file(d / "calib.txt") && is_dir(d / "image_0")) return true;
  return is_dir(euroc_root(d) / "cam0") && is_dir(euroc_root(d) / "cam1");
}

DatasetFormat detect_dataset_format(const std::string& dir) {
  const fs::path d(dir);
  if (!is_dir(d)) throw InputError("dataset folder not found: " + dir);
  if (is_file(d / "calib.yaml") && (is_file(d / "poses.txt") || is_dir(d / "left")))
    return DatasetFormat::kGridwalk;
  if (is_dir(d / "image_0") || is_file(d / "calib.txt")) {
    if (!is_file(d / "calib.txt")) throw InputError("KITTI sequence " + dir + " has no calib.txt");
    if (!is_dir(d / "image_0")) throw InputError("KITTI sequence " + dir + " has no image_0/");
    return DatasetFormat::kKitti;
  }
  if (is_dir(euroc_root(d) / "cam0") || is_dir(euroc_root(d) / "cam1"))
    return DatasetFormat::kEuroc;
  if (is_dir(d / "left") || is_file(d / "poses.txt"))
    throw InputError("dataset " + dir + " has no calib.yaml");
  throw InputError("not a stereo dataset: " + dir +
                   " (expected calib.yaml, poses.txt, left/, right/ as gridwalk render writes; "
                   "image_0/, image_1/, calib.txt of a KITTI odometry sequence; or mav0/cam0, "
                   "mav0/cam1 of an EuRoC/ASL sequence)");
}

std::vector<std::string> find_datasets(const std::string& dir) {
  if (is_dataset_folder(dir)) return {dir};
  std::vector<std::string> out;
  auto subfolders = [](const fs::path& p) {
    std::vector<fs::path> s;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(p, ec))
      if (is_dir(e.path())) s.push_back(e.path());
    std::sort(s.begin(), s.end());
    return s;
  };
  for (const fs::path& a : subfolders(dir)) {
    if (is_dataset_folder(a.string())) {
      out.push_back(a.string());
      continue;
    }
    for (const fs::path& b : subfolders(a))
      if (is_dataset_folder(b.string())) out.push_back(b.string());
  }
  return out;
}

StereoDataset open_dataset(const std::string& dir, const DatasetOptions& options) {
  options.validate();
  StereoDataset d;
  d.dir = dir;
  d.format = detect_dataset_format(dir);
  if (options.poses_frame == PosesFrame::kFirstCamera && !options.poses_path.empty()) {
    // The layout's files without its poses, then the given ones in the first camera's frame.
    DatasetOptions bare = options;
    bare.poses_path.clear();
    bare.require_poses = false;
    d = open_dataset(dir, bare);
    const PoseFile pf = read_pose_file(options.poses_path);
    std::vector<Eigen::Isometry3d> poses;
    for (const StampedPose& p : pf.poses) poses.push_back(p.X_WS);
    set_first_camera_poses(&d, poses, options.poses_path, options);
    return d;
  }
  switch (d.format) {
    case DatasetFormat::kGridwalk:
      open_gridwalk(dir, options, &d);
      break;
    case DatasetFormat::kKitti:
      open_kitti(dir, options, &d);
      break;
    case DatasetFormat::kEuroc:
      open_euroc(dir, options, &d);
      break;
  }
  for (const DatasetFrame& f : d.frames) {
    if (!f.has_pose) continue;
    if (d.frames_with_pose == 0 && d.format != DatasetFormat::kKitti)
      d.world_from_first_camera = f.X_WL;
    ++d.frames_with_pose;
  }
  if (d.format == DatasetFormat::kKitti && !d.frames.empty() && d.frames[0].has_pose)
    d.world_from_first_camera = d.frames[0].X_WL;
  if (options.require_poses && d.frames_with_pose == 0 && !d.frames.empty()) {
    throw InputError("dataset " + dir + ": no frame has a pose (" + d.frames[0].pose_note + ")");
  }
  return d;
}

void create_dataset_folders(const std::string& dir) {
  std::error_code ec;
  for (const char* sub : {"left", "right", "depth"}) {
    fs::create_directories(fs::path(dir) / sub, ec);
    if (!fs::is_directory(fs::path(dir) / sub)) {
      throw InputError("cannot create " + (fs::path(dir) / sub).string() +
                       (ec ? ": " + ec.message() : ""));
    }
  }
}

StereoCalibration parse_kitti_calibration(const std::string& text, const std::string& source,
                                          cv::Size size) {
  std::map<std::string, std::vector<double>> rows;
  std::istringstream in(text);
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    const auto colon = line.find(':');
    if (colon == std::string::npos) {
      if (!trim(line).empty())
        throw InputError(source + " line " + std::to_string(number) + ": no \"KEY:\" (" +
                         trim(line).substr(0, 40) + ")");
      continue;
    }
    const std::string key = trim(line.substr(0, colon));
    if (key != "P0" && key != "P1") continue;  // P2, P3, Tr, ...: not needed
    std::istringstream fields(line.substr(colon + 1));
    std::vector<double> v;
    std::string token;
    while (fields >> token) {
      double x = 0;
      if (!parse_number(token, &x))
        throw InputError(source + ": " + key + " value " + std::to_string(v.size() + 1) + " = " +
                         token + " (not a finite number)");
      v.push_back(x);
      if (v.size() > 12) break;
    }
    if (v.size() != 12)
      throw InputError(source + ": " + key + " has " + std::to_string(v.size()) +
                       " values (expected 12: a 3x4 projection matrix, row-major)");
    rows[key] = v;
  }
  for (const char* key : {"P0", "P1"})
    if (!rows.count(key)) throw InputError(source + ": no " + key + " row");
  const std::vector<double>& p0 = rows["P0"];
  const std::vector<double>& p1 = rows["P1"];
  if (!(p0[0] > 0) || !(p0[5] > 0))
    throw InputError(source + ": P0 focal lengths " + format_number(p0[0]) + ", " +
                     format_number(p0[5]) + " (expected > 0)");
  if (std::abs(p0[3]) > 1e-9 * p0[0] || std::abs(p0[7]) > 1e-6 || std::abs(p0[11]) > 1e-9)
    throw InputError(source + ": P0 has a translation (expected the left camera at the origin)");
  const double baseline = -p1[3] / p1[0];
  if (!(baseline > 0) || !std::isfinite(baseline))
    throw InputError(source + ": P1 gives baseline -P1[0][3] / P1[0][0] = " +
                     format_number(baseline) + " m (expected > 0: P1 must hold the baseline)");
  for (const int i : {0, 1, 2, 5, 6, 10}) {
    if (std::abs(p1[static_cast<std::size_t>(i)] - p0[static_cast<std::size_t>(i)]) >
        1e-6 * std::max(1.0, std::abs(p0[static_cast<std::size_t>(i)])))
      throw InputError(source + ": P1's camera matrix differs from P0's at element " +
                       std::to_string(i) + " (" + format_number(p1[static_cast<std::size_t>(i)]) +
                       " vs " + format_number(p0[static_cast<std::size_t>(i)]) +
                       "); a rectified pair shares one");
  }
  if (size.width < 1 || size.height < 1) throw InputError(source + ": no image size");
  StereoCalibration c;
  c.rectified = true;
  c.image_size = size;
  c.K_left = cv::Matx33d(p0[0], p0[1], p0[2], p0[4], p0[5], p0[6], p0[8], p0[9], p0[10]);
  c.K_right = c.K_left;
  c.T = cv::Vec3d(-baseline, 0, 0);
  return c;
}

EurocCamera parse_euroc_camera(const std::string& text, const std::string& source) {
  // OpenCV writes "%YAML:1.0" as the first line, which YAML itself does not take.
  std::string body = text;
  if (body.rfind("%YAML", 0) == 0) {
    const auto eol = body.find('\n');
    body = eol == std::string::npos ? std::string() : body.substr(eol + 1);
  }
  YAML::Node n;
  try {
    n = YAML::Load(body);
  } catch (const YAML::Exception& ex) {
    throw InputError("cannot parse " + source + ": " + ex.what());
  }
  if (!n.IsMap()) throw InputError(source + ": not a YAML mapping");
  FieldErrors e;
  EurocCamera c;
  try {
    if (n["camera_model"] && n["camera_model"].IsScalar() &&
        n["camera_model"].Scalar() != "pinhole")
      e.add("camera_model", n["camera_model"].Scalar(), "pinhole");
    if (n["distortion_model"] && n["distortion_model"].IsScalar() &&
        n["distortion_model"].Scalar() != "radial-tangential")
      e.add("distortion_model", n["distortion_model"].Scalar(),
            "radial-tangential (k1 k2 p1 p2; other models are not supported)");
    const std::vector<double> res = yaml_numbers(n, "resolution", 2, &e);
    if (res.size() == 2) {
      if (!(res[0] >= 1 && res[0] <= 65536 && res[1] >= 1 && res[1] <= 65536) ||
          res[0] != std::floor(res[0]) || res[1] != std::floor(res[1]))
        e.add("resolution", format_number(res[0]) + ", " + format_number(res[1]),
              "width, height in pixels");
      else
        c.size = cv::Size(static_cast<int>(res[0]), static_cast<int>(res[1]));
    }
    const std::vector<double> k = yaml_numbers(n, "intrinsics", 4, &e);
    if (k.size() == 4) {
      if (!(k[0] > 0) || !(k[1] > 0))
        e.add("intrinsics", format_number(k[0]) + ", " + format_number(k[1]),
              "positive focal lengths fu, fv");
      c.K = cv::Matx33d(k[0], 0, k[2], 0, k[1], k[3], 0, 0, 1);
    }
    c.D = yaml_numbers(n, "distortion_coefficients", 4, &e);
    const YAML::Node t = n["T_BS"];
    if (!t) {
      e.add("T_BS", "missing", "a 4x4 matrix (rows, cols, data)");
    } else if (!t.IsMap()) {
      e.add("T_BS", "not a mapping", "rows, cols, data");
    } else {
      const std::vector<double> m = yaml_numbers(t, "data", 16, &e);
      if (m.size() == 16) {
        Eigen::Matrix4d M;
        for (int i = 0; i < 16; ++i) M(i / 4, i % 4) = m[static_cast<std::size_t>(i)];
        const Eigen::Matrix3d R = M.topLeftCorner<3, 3>();
        const double err = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
        if (!(err < 1e-3) || !(R.determinant() > 0) ||
            (M.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-9) {
          e.add("T_BS", "not a rigid transform (|R^T R - I| = " + format_number(err) + ")",
                "a rotation and a translation, last row 0 0 0 1");
        } else {
          c.X_BS.linear() = Eigen::Quaterniond(R).normalized().toRotationMatrix();
          c.X_BS.translation() = M.topRightCorner<3, 1>();
        }
      }
    }
  } catch (const YAML::Exception& ex) {
    throw InputError("cannot read " + source + ": " + ex.what());
  }
  e.throw_if_any("bad EuRoC camera " + source);
  return c;
}

std::vector<std::pair<long long, std::string>> parse_euroc_image_list(const std::string& text,
                                                                      const std::string& source) {
  std::vector<std::pair<long long, std::string>> out;
  std::istringstream in(text);
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    const std::string l = trim(line);
    if (l.empty() || l[0] == '#') continue;
    const auto comma = l.find(',');
    long long t = 0;
    if (comma == std::string::npos || !parse_integer(l.substr(0, comma), &t) || t < 0)
      throw InputError(source + " line " + std::to_string(number) + ": " + l.substr(0, 60) +
                       " (expected t_ns,filename)");
    const std::string name = trim(l.substr(comma + 1));
    if (name.empty() || name.find('/') != std::string::npos || name.find("..") != std::string::npos)
      throw InputError(source + " line " + std::to_string(number) + ": file name \"" + name +
                       "\" (expected a plain file name in data/)");
    out.emplace_back(t, name);
  }
  if (out.empty()) throw InputError(source + ": no images listed");
  return out;
}

std::vector<StampedPose> parse_euroc_groundtruth(const std::string& text,
                                                 const std::string& source) {
  std::vector<StampedPose> out;
  std::istringstream in(text);
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    const std::string l = trim(line);
    if (l.empty() || l[0] == '#') continue;
    std::vector<std::string> fields;
    std::stringstream s(l);
    std::string f;
    while (std::getline(s, f, ',') && fields.size() < 32) fields.push_back(f);
    long long t = 0;
    double v[7];
    bool ok = fields.size() >= 8 && parse_integer(fields[0], &t);
    for (int i = 0; ok && i < 7; ++i)
      ok = parse_number(fields[static_cast<std::size_t>(i) + 1], &v[i]);
    if (!ok)
      throw InputError(source + " line " + std::to_string(number) +
                       ": expected t_ns, p_x, p_y, p_z, q_w, q_x, q_y, q_z, ...");
    const Eigen::Quaterniond q(v[3], v[4], v[5], v[6]);
    if (std::abs(q.norm() - 1) > 1e-3)
      throw InputError(source + " line " + std::to_string(number) + ": quaternion norm " +
                       format_number(q.norm()) + " (expected 1)");
    StampedPose p;
    p.stamp = static_cast<double>(t) * 1e-9;
    p.X_WS.linear() = q.normalized().toRotationMatrix();
    p.X_WS.translation() = Eigen::Vector3d(v[0], v[1], v[2]);
    out.push_back(p);
  }
  if (out.empty()) throw InputError(source + ": no poses");
  return out;
}

}  // namespace gridwalk::stereo
