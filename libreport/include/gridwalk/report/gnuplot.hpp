#pragma once
/// @file
/// Figures drawn by gnuplot: the project writes the data and a script, gnuplot draws the axes,
/// text and curves (PNG through pngcairo, SVG beside it).

#include <string>

namespace gridwalk::report {

/// The gnuplot program: $GRIDWALK_GNUPLOT, else `gnuplot` on the PATH; empty when there is none.
std::string gnuplot_program();

/// Draws `script` (gnuplot commands without terminal or output) into `stem`.png (width x height
/// pixels) and `stem`.svg. Both are written to temporary files and renamed, so that a failed or
/// interrupted plot leaves nothing half-written. The script runs in `data_dir`, so that it names
/// its data files relative to it.
/// @throws InputError when gnuplot is missing (saying how to install it) or fails (with its
/// message and the script's path).
void plot(const std::string& script, const std::string& stem, int width, int height,
          const std::string& data_dir);

/// A string as a gnuplot string literal in double quotes.
std::string quoted(const std::string& text);

}  // namespace gridwalk::report
