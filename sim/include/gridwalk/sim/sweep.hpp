#pragma once
/// @file
/// A sweep's results: each course's run (its run folder's summary.json, and exit.json the sweep
/// writes beside it when the run's process ends) judged against what the course expects, and the
/// totals and rates by obstacle kind (OUT/sweep.json, OUT/sweep.csv).

#include <limits>
#include <string>
#include <vector>

#include "gridwalk/sim/courses.hpp"

namespace gridwalk::sim {

enum class RunOutcome {
  kPassed,     //!< expected to pass: past the last obstacle, untouched, clearance kept, upright
  kStopped,    //!< expected to stop: stopped untouched before the blocking obstacle, the ones
               //!< before it passed, the stop naming the obstacle's place
  kWrongStop,  //!< stopped where it should have gone on (or somewhere else than it should)
  kTouched,    //!< a contact with the scene, or a clearance of min_clearance_m or less
  kFell,       //!< the robot fell
  kError,      //!< the run did not end with a summary (the process failed or was interrupted)
  kWrongPass,  //!< went past an obstacle the robot's limits say it cannot pass, untouched
};
const char* run_outcome_name(RunOutcome o);
/// Every outcome, in the order above.
std::vector<RunOutcome> all_run_outcomes();

/// What a course's run folder says: its summary.json (gridwalk simulate) and exit.json (the
/// sweep's record of the process).
struct RunFacts {
  bool has_summary = false;
  bool has_exit = false;
  int exit_code = -1;        //!< the simulate process's (-1: no exit.json)
  std::string error;         //!< the process's last line on stderr when it failed
  double process_wall_s = 0;  //!< the process's wall time (exit.json)
  bool fell = false;
  std::string fall_reason;
  int contacts = 0;
  double min_clearance_m = -1;
  double final_x_m = 0, final_rear_x_m = 0, final_front_x_m = 0;
  bool stopped = false, goal_reached = false, interrupted = false;
  std::string stop_reason;
  double stop_x_m = std::numeric_limits<double>::quiet_NaN();
  double sim_time_s = 0, wall_time_s = 0;
};

/// A summary.json's facts. @throws InputError naming `source` and the field.
RunFacts parse_run_summary(const std::string& json_text, const std::string& source);
/// An exit.json's (exit_code, wall_time_s, error) into `facts`.
/// @throws InputError naming `source` and the field.
void parse_run_exit(const std::string& json_text, const std::string& source, RunFacts* facts);
/// The facts of RUN_DIR (what is there of summary.json and exit.json).
/// @throws InputError when one of them is there but not what gridwalk writes.
RunFacts read_run_facts(const std::string& run_dir);

/// Writes RUN_DIR/exit.json (atomically): the process's exit code, wall time and last error line.
void write_run_exit(const std::string& run_dir, int exit_code, double wall_time_s,
                    const std::string& error);

struct CourseJudgement {
  RunOutcome outcome = RunOutcome::kError;
  int obstacles_passed = 0;  //!< obstacles wholly behind the robot's rearmost link at the end
  std::string note;          //!< why, in a line
};

struct JudgeOptions {
  double min_clearance_m = 0.02;  //!< a pass keeps more than this from every surface
  /// A right stop names the blocking obstacle: its x within this of the obstacle's extent [m].
  double stop_place_tolerance_m = 0.15;
};

/// The outcome of a course's run against what the course expects.
CourseJudgement judge_course(const Course& course, const RunFacts& facts,
                             const JudgeOptions& options = JudgeOptions());

struct SweepRow {
  const Course* course = nullptr;
  RunFacts facts;
  CourseJudgement judgement;
};

/// OUT/sweep.json (per course and totals: outcomes, rates by obstacle kind and setting, the
/// median wall time per course and real-time factor) and OUT/sweep.csv (a row per course), both
/// atomically. `wall_s` is this invocation's wall time, `ran` the runs it made, `jobs` its
/// processes at a time (the throughput is of those).
void write_sweep_results(const std::string& out_dir, const CourseSet& set,
                         const std::vector<SweepRow>& rows, double wall_s, int ran, int jobs,
                         const std::vector<std::string>& simulate_options);

}  // namespace gridwalk::sim
