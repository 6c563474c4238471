#pragma once
/// @file
/// The run folder: every file a walk (`gridwalk walk`) or a gate simulation (`gridwalk simulate`,
/// or a GateSimulation run from code) leaves, its name and its columns, written here and only
/// here (the figures read them by these names):
///   summary.json   what happened (gate_summary(), the walk's summary)
///   trace.csv      the physics every 10 ms: the root, the trunk's attitude, the CoP, the soles'
///                  forces, slip, contacts
///   pattern.csv    the planned ZMP, the mass point (CoM) and the soles every 20 ms
///   footsteps.csv  every sole placement with its contact rectangle (the support polygons)
///   postures.json  every link collision box's pose every 0.1 s (snapshots, the 3D view)
///   fig13_space.csv, fig13_steps.csv, fig13_gates.csv  the paper's Fig. 13: the movable space
///                  along the path, the robot at each step, the boards' openings
///   paths.csv      the root at each view: true, estimated, legs + IMU alone
///   scene.yaml, truth.tum, estimate.tum, map.bt, occupied.pcd, map.gwm

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "gridwalk/loco/pattern_generator.hpp"
#include "gridwalk/sim/gate_simulation.hpp"
#include "gridwalk/sim/physics.hpp"
#include "gridwalk/sim/scene.hpp"

namespace gridwalk::report {

/// The files' names.
namespace run_file {
inline constexpr char kSummary[] = "summary.json";
inline constexpr char kTrace[] = "trace.csv";
inline constexpr char kPattern[] = "pattern.csv";
inline constexpr char kFootsteps[] = "footsteps.csv";
inline constexpr char kPostures[] = "postures.json";
inline constexpr char kFig13Space[] = "fig13_space.csv";
inline constexpr char kFig13Steps[] = "fig13_steps.csv";
inline constexpr char kFig13Gates[] = "fig13_gates.csv";
inline constexpr char kPaths[] = "paths.csv";
inline constexpr char kScene[] = "scene.yaml";
inline constexpr char kTruth[] = "truth.tum";
inline constexpr char kEstimate[] = "estimate.tum";
inline constexpr char kOctree[] = "map.bt";
inline constexpr char kOccupied[] = "occupied.pcd";
inline constexpr char kMap[] = "map.gwm";
}  // namespace run_file

/// A CSV table with named columns, written at once (atomically): every row has one value per
/// column (a row of another length is a programming error: std::logic_error naming the file's
/// columns).
class CsvWriter {
 public:
  explicit CsvWriter(std::vector<std::string> columns, int precision = 7);
  void add(const std::vector<double>& row);
  const std::vector<std::string>& columns() const { return columns_; }
  std::size_t rows() const { return rows_; }
  std::string str() const { return out_; }
  void write(const std::string& path) const;

 private:
  std::vector<std::string> columns_;
  int precision_;
  std::string out_;
  std::size_t rows_ = 0;
};

/// pattern.csv's columns: t_s, zmp_ref_{x,y}_m, com_{x,y,z}_m (the planned mass point), support
/// (0 double, 1 left, 2 right), left_{x,y}_m, left_yaw_rad, right_..., com_error_{x,y}_m; with
/// the model, then base_{x,y,z}_m, base_q{x,y,z,w}, every joint as JOINT_rad, com_model_{x,y,z}_m
/// (the multibody model's CoM), zmp_cart_{x,y}_m (the cart-table ZMP of the mass point); with
/// the multibody ZMP too, zmp_multibody_{x,y}_m and support_margin_m.
std::vector<std::string> pattern_columns(const loco::RobotModel* model = nullptr,
                                         bool multibody = false);

/// What gridwalk pattern adds to pattern.csv (see pattern_columns).
struct PatternDetail {
  const loco::RobotModel* model = nullptr;  //!< the whole body's columns
  const loco::MultibodyZmp* multibody = nullptr;
  double gravity = 9.81;
};

/// Writes `pattern` as pattern.csv's columns to `path` (atomically), every `every`-th sample
/// and the last.
void write_pattern_csv(const std::string& path, const loco::Pattern& pattern, int every = 4,
                       const PatternDetail& detail = PatternDetail());

/// Writes pattern.csv (every `every`-th sample) and footsteps.csv of `pattern` into `dir`.
void write_pattern_files(const std::string& dir, const loco::Pattern& pattern,
                         const loco::SoleShape& sole, int every = 4);

/// Writes postures.json of a walk into `dir` (atomically).
void write_postures(const std::string& dir, const sim::WalkResult& walk);

/// Writes trace.csv of a walk into `dir` (atomically).
void write_trace(const std::string& dir, const sim::WalkResult& walk);

/// Writes fig13_space.csv, fig13_steps.csv and fig13_gates.csv into `dir`.
void write_fig13(const std::string& dir, const sim::GateSimResult& r, const sim::Scene& scene);

/// Writes paths.csv into `dir`.
void write_paths(const std::string& dir, const sim::GateSimResult& r);

/// summary.json of a walk in physics (gridwalk walk): the result and the physics' options.
nlohmann::json walk_summary(const sim::WalkResult& r, const sim::PhysicsOptions& physics);

/// summary.json of a gate simulation: the result, the options that shaped it, the goal, and
/// the stages' wall times and shares. `scene_label` names the scene (a file, or what it is).
nlohmann::json gate_summary(const sim::GateSimResult& r, const sim::GateSimOptions& o,
                            double goal_x_m, double goal_y_m, const std::string& scene_label);

/// Writes a gate simulation's whole run folder into `dir` (made if needed): everything
/// `gridwalk simulate` writes but the report (gridwalk report, or write_gate_report, makes it
/// from the folder). Returns summary.json's content.
/// @throws InputError when the folder cannot be made or written.
nlohmann::json write_gate_run(const std::string& dir, const sim::GateSimulation& simulation,
                              const sim::Scene& scene, const sim::GateSimOptions& options,
                              const sim::GateSimResult& r, const std::string& scene_label);

}  // namespace gridwalk::report

namespace gridwalk::sim {
/// The results to JSON (nlohmann-json finds these by the types' namespace).
void to_json(nlohmann::json& j, const StepRecord& s);
void to_json(nlohmann::json& j, const StageTimes& t);
}  // namespace gridwalk::sim
