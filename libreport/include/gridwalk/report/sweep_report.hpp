#pragma once
/// @file
/// A sweep's HTML report: OUT/report/index.html with the rates, the outcomes plotted against the
/// obstacles' parameters, and a table of every course linked to its run's own report.

#include <string>
#include <vector>

namespace gridwalk::report {

struct SweepReport {
  std::string index_html;             //!< its path
  std::vector<std::string> figures;   //!< the figures made (stems)
  std::vector<std::string> failures;  //!< what could not be made, and why
};

/// Builds OUT/report/ from OUT/sweep.json (gridwalk sweep). A figure that cannot be made is
/// listed in `failures` (and in the page); index.html is written last, atomically.
/// @throws InputError when OUT has no sweep.json, or it is not what gridwalk sweep writes.
SweepReport write_sweep_report(const std::string& out_dir);

}  // namespace gridwalk::report
