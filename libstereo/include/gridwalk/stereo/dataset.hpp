#pragma once
/// @file
/// Stereo sequences on disk in the layouts people have them, read as they are:
///
/// - **gridwalk** (what `gridwalk render` writes): `DIR/calib.yaml` (OpenCV FileStorage),
///   `DIR/poses.txt` (TUM lines: the left camera in the world, x right, y down, z forward),
///   `DIR/left/NNNNNN.png`, `DIR/right/NNNNNN.png` (frame N in the order of poses.txt), and
///   optionally `DIR/depth/NNNNNN.pfm` (true depth along the left camera's axis, inf = none).
///   The map's world is the poses' world.
/// - **kitti** (the KITTI odometry download, `.../sequences/NN`): `image_0/` (left) and
///   `image_1/` (right) PNGs, rectified; `calib.txt` with rows `P0:` and `P1:` (3x4 projection
///   matrices; other rows ignored; baseline = -P1[0][3] / P1[0][0]); `times.txt` when present
///   (else 0.1 s a frame, KITTI's 10 Hz). Poses (KITTI rows or TUM lines) from `--poses`, else
///   `../../poses/NN.txt`: the left camera in the first left camera's frame (x right, y down,
///   z forward). The map's world has its floor z = 0 on the road under the first camera (a plane
///   fitted to the first pair's stereo points, see ground_plane.hpp), x forward along the first
///   camera's optical axis projected on it, y left, z up; when no plane is found (or
///   fit_ground is off), the first camera is level, kitti_camera_height_m (1.65 m, KITTI's
///   mounting height) above the floor.
/// - **euroc** (EuRoC / ASL, the folder holding `mav0/`, or `mav0/` itself): `cam0/` (left) and
///   `cam1/` (right), each with `data.csv` (`t_ns,filename`), `data/<t_ns>.png` and
///   `sensor.yaml` (intrinsics fu fv cu cv, radial-tangential distortion k1 k2 p1 p2, `T_BS`:
///   the camera in the body frame); the pair is undistorted and rectified. Poses from `--poses`
///   (TUM lines: the body B in the world) or `mav0/state_groundtruth_estimate0/data.csv`; the
///   left camera's pose is T_WB * T_BS, T_WB at the nearest stamp (frames further than
///   max_pose_gap_s from any pose have none). The map's world is the poses' world (EuRoC: the
///   Vicon frame, z up).
///
/// Frames are read one at a time (image paths here); `world_from_first_camera` is the first
/// left camera's pose in the map's world, for every layout.

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "gridwalk/core/tum.hpp"
#include "gridwalk/stereo/calibration.hpp"

namespace gridwalk::stereo {

enum class DatasetFormat { kGridwalk, kKitti, kEuroc };
/// "gridwalk", "kitti", "euroc".
const char* dataset_format_name(DatasetFormat f);

/// The frame the poses of --poses are in.
enum class PosesFrame {
  kDataset,      //!< the layout's own convention (see the file's comment)
  kFirstCamera,  //!< the left camera in the first left camera's frame, one pose a frame in order
                 //!< (what `gridwalk odometry` writes); the world is placed as KITTI's
};

struct DatasetOptions {
  /// Poses instead of the dataset's own (TUM lines or KITTI rows; their frame as poses_frame).
  std::string poses_path;
  PosesFrame poses_frame = PosesFrame::kDataset;
  /// false: a dataset without poses opens (every frame has_pose = false), for odometry.
  bool require_poses = true;
  /// EuRoC: a frame further than this from every ground-truth stamp has no pose [s].
  double max_pose_gap_s = 0.02;
  /// KITTI: place the first camera on the floor plane seen in the first pair.
  bool fit_ground = true;
  /// KITTI: the first left camera's height above the floor when no plane is fitted [m].
  double kitti_camera_height_m = 1.65;
  /// @throws InputError naming every bad field.
  void validate() const;
};

struct DatasetFrame {
  std::string left_path, right_path;
  std::string depth_path;  //!< true depth (gridwalk layout only; may not exist)
  double stamp_s = 0;      //!< capture time [s]
  /// Why the frame cannot be used at all (no right image with its stamp, ...); empty: fine.
  std::string problem;
  bool has_pose = false;
  std::string pose_note;  //!< why there is no pose
  /// The raw (unrectified) left camera L in the map's world W (camera axes x right, y down,
  /// z forward).
  Eigen::Isometry3d X_WL = Eigen::Isometry3d::Identity();
};

struct StereoDataset {
  std::string dir;
  DatasetFormat format = DatasetFormat::kGridwalk;
  StereoCalibration calibration;
  std::vector<DatasetFrame> frames;
  /// The first left camera in the map's world (identity when no frame has a pose).
  Eigen::Isometry3d world_from_first_camera = Eigen::Isometry3d::Identity();
  /// How the map's world is placed ("the poses' world", "ground plane of frame 0: ...").
  std::string world_frame;
  std::string poses_source;  //!< the file the poses came from ("" when none)
  std::size_t frames_with_pose = 0;
  /// EuRoC: the largest time between a frame and the ground-truth stamp it took [s].
  double pose_gap_max_s = 0;

  std::size_t size() const { return frames.size(); }
  const std::string& left_path(std::size_t i) const { return frames[i].left_path; }
  const std::string& right_path(std::size_t i) const { return frames[i].right_path; }
  const std::string& depth_path(std::size_t i) const { return frames[i].depth_path; }
};

/// Frame file name: 000042.
std::string frame_name(std::size_t frame);

/// The layout of a folder. @throws InputError naming the folder and what was looked for.
DatasetFormat detect_dataset_format(const std::string& dir);

/// Whether `dir` holds a dataset of a known layout.
bool is_dataset_folder(const std::string& dir);

/// `dir` itself when it is a dataset, else the datasets among its subfolders and theirs (two
/// levels: a KITTI download's `sequences/NN`), sorted; empty when there are none.
std::vector<std::string> find_datasets(const std::string& dir);

/// Opens a dataset folder of any layout (the calibration, the frames, the poses; images are read
/// one at a time). @throws InputError naming the folder or the file that is missing or malformed.
StereoDataset open_dataset(const std::string& dir, const DatasetOptions& options = {});

/// Creates DIR, DIR/left, DIR/right and DIR/depth. @throws InputError when it cannot.
void create_dataset_folders(const std::string& dir);

// Readers of the layouts' files, for tests and fuzzing. Each throws InputError naming `source`.

/// KITTI `calib.txt`: P0 and P1 (other rows ignored) into a rectified calibration of `size`.
StereoCalibration parse_kitti_calibration(const std::string& text, const std::string& source,
                                          cv::Size size);

/// An EuRoC camera's `sensor.yaml`.
struct EurocCamera {
  cv::Size size;
  cv::Matx33d K = cv::Matx33d::eye();
  std::vector<double> D;                                   //!< k1 k2 p1 p2
  Eigen::Isometry3d X_BS = Eigen::Isometry3d::Identity();  //!< the sensor S in the body B
};
EurocCamera parse_euroc_camera(const std::string& text, const std::string& source);

/// An EuRoC `data.csv` of a camera: (t_ns, file name) rows after the header.
std::vector<std::pair<long long, std::string>> parse_euroc_image_list(const std::string& text,
                                                                      const std::string& source);

/// EuRoC `state_groundtruth_estimate0/data.csv`: t_ns, p (3), q (w x y z), ... as TUM poses
/// (stamps in seconds).
std::vector<StampedPose> parse_euroc_groundtruth(const std::string& text,
                                                 const std::string& source);

/// The rotation from the map's world (x forward, y left, z up) to a camera looking along +x
/// (x right, y down, z forward): R_WC.
Eigen::Matrix3d R_world_camera_forward();

/// Where the first left camera stands in a world whose floor is z = 0: the ground plane fitted
/// to the first pair (fit_ground), else level at kitti_camera_height_m. `note` says which.
Eigen::Isometry3d place_first_camera(const StereoCalibration& calibration,
                                     const std::string& left_path, const std::string& right_path,
                                     const DatasetOptions& options, std::string* note);

/// Replaces the frames' poses by `poses` (the left camera in the first one's frame, one a frame
/// in order), the world placed by place_first_camera(). @throws InputError when there are fewer
/// poses than frames (naming `source`).
void set_first_camera_poses(StereoDataset* dataset, const std::vector<Eigen::Isometry3d>& poses,
                            const std::string& source, const DatasetOptions& options);

}  // namespace gridwalk::stereo
