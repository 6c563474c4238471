#pragma once
/// @file
/// The gate simulation's HTML report: DIR/report/index.html with the summary, the figures and an
/// interactive 3D view (three.js, bundled into gridwalk at build time: it opens with no network).

#include <string>
#include <string_view>
#include <vector>

#include "gridwalk/report/figures.hpp"

namespace gridwalk::report {

/// The 3D viewer's script (three.js and the viewer, minified); empty when gridwalk was built
/// without it (npm was not found at build time).
std::string_view viewer_script();

struct ReportResult {
  std::string index_html;             //!< its path
  std::vector<Figure> figures;        //!< the figures made
  std::vector<std::string> failures;  //!< what could not be made, and why
  bool viewer = false;                //!< the 3D view is in the report
  int map_cells = 0;                  //!< occupied cells in the 3D view
  int postures = 0;                   //!< robot postures on the time slider
};

/// Builds RUN_DIR/report/ from the files of a gate simulation's run folder (summary.json,
/// trace.csv, pattern.csv, footsteps.csv, postures.json, fig13_*.csv, scene.yaml, map.gwm).
/// A figure that cannot be made is listed in `failures` (and in the page) and the others are
/// still made; index.html is written last, atomically.
/// @throws InputError when RUN_DIR has no summary.json.
ReportResult write_gate_report(const std::string& run_dir);

}  // namespace gridwalk::report
