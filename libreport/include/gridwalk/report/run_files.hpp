#pragma once
/// @file
/// The files a walking run leaves for its figures and report, beside trace.csv and summary.json:
///   pattern.csv    the planned ZMP, the mass point (CoM) and the soles every 20 ms
///   footsteps.csv  every sole placement with its contact rectangle (the support polygons)
///   postures.json  every link collision box's pose every 0.1 s (snapshots, the 3D view)

#include <string>

#include "gridwalk/loco/pattern_generator.hpp"
#include "gridwalk/sim/physics.hpp"

namespace gridwalk::report {

/// Writes pattern.csv and footsteps.csv of `pattern` into `dir` (atomically), the pattern every
/// `every`-th sample.
void write_pattern_files(const std::string& dir, const loco::Pattern& pattern,
                         const loco::SoleShape& sole, int every = 4);

/// Writes postures.json of a walk into `dir` (atomically).
void write_postures(const std::string& dir, const sim::WalkResult& walk);

/// Writes trace.csv of a walk into `dir` (atomically).
void write_trace(const std::string& dir, const sim::WalkResult& walk);

}  // namespace gridwalk::report
