#pragma once
// Command-line wiring shared by the subcommands (no library logic here).

#include <CLI/CLI.hpp>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include <Eigen/Geometry>

namespace gridwalk::tools {

/// Subcommands register the function that runs them; it returns the exit code.
using CommandFn = std::function<int()>;
void set_command(CLI::App* sub, CommandFn fn);
/// The command of the parsed subcommand chain, or nullptr.
const CommandFn* selected_command(const CLI::App& app);

/// Parses "a:b" into two numbers. @throws InputError naming `option` and `text`.
void parse_pair(const std::string& option, const std::string& text, double* a, double* b);

/// Prints JSON to stdout, indented.
void print_json(const nlohmann::json& j);

/// Median of a list of numbers (the list is reordered).
double median(std::vector<double> values);

}  // namespace gridwalk::tools

namespace gridwalk::tools {
/// Registers stereo, stereo-eval, bench stereo and demo.
void add_stereo_commands(CLI::App& app);
/// Registers render, map, compare and bench map (bench must exist: `bench` is shared).
void add_map_commands(CLI::App& app, CLI::App* bench);

/// Registers pattern, walk and bench walk.
void add_loco_commands(CLI::App& app, CLI::App* bench);
/// Registers simulate.
void add_sim_commands(CLI::App& app);
/// Registers odometry.
void add_odometry_commands(CLI::App& app);
/// Registers courses and sweep.
void add_sweep_commands(CLI::App& app);
}  // namespace gridwalk::tools

namespace gridwalk::stereo {
struct StereoDataset;
}
namespace gridwalk::odometry {
struct DatasetOdometry;
struct TrajectoryErrors;
}  // namespace gridwalk::odometry
namespace gridwalk::tools {
/// The odometry's summary (frames, lost frames, time, and the errors against the dataset's own
/// poses when it has them for every frame); `errors` gets those.
nlohmann::json odometry_summary(const stereo::StereoDataset& dataset,
                                const odometry::DatasetOdometry& run,
                                const std::vector<Eigen::Isometry3d>& estimate,
                                odometry::TrajectoryErrors* errors);
/// poses_kitti.txt and poses.tum of a run into `dir`.
void write_odometry_poses(const stereo::StereoDataset& dataset,
                          const odometry::DatasetOdometry& run, const std::string& dir);

/// Progress of a long run on stderr, at most twice a second, with an estimate of the time left.
class Progress {
 public:
  Progress(std::string what, std::size_t total);
  /// `done` items finished; `detail` is appended to the line.
  void update(std::size_t done, const std::string& detail = "");
  void finish();

 private:
  std::string what_;
  std::size_t total_;
  double start_s_, last_s_ = -1;
};

/// Seconds on a steady clock.
double now_s();

/// Ctrl-C (SIGINT) and SIGTERM set a flag that long runs check between frames or steps: they stop
/// there, write what they have (complete files) and exit with 130. A second Ctrl-C ends the
/// process at once.
void install_interrupt_handler();
bool interrupted();
constexpr int kInterruptedExit = 130;
}  // namespace gridwalk::tools
