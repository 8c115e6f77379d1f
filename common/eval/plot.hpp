// PNG plots of an Evaluation, drawn by gnuplot (Debian: gnuplot-nox) run as a
// child process on a generated script: left the trajectories seen from above
// (estimate coloured by its error), right the error over time or distance.
#pragma once

#include <string>

#include "common/core/result.hpp"
#include "common/eval/evaluate.hpp"

namespace omnislam::eval {

struct PlotOptions {
  std::string gnuplot = "gnuplot";  ///< program name (searched on PATH) or path
  bool x_is_distance = false;       ///< error panel x axis: travelled distance instead of time
  int width_px = 1600, height_px = 700;
};

/// Full path of `program` (as given when it has a '/', else searched on
/// PATH), or an error saying it is missing and how to install it.
Result<std::string> find_program(const std::string& program);

/// The two axes (0 = x, 1 = y, 2 = z) with the largest extent of the
/// reference positions, in increasing order — the "top view" plane.
std::pair<int, int> top_view_axes(const Evaluation& evaluation);

/// The gnuplot script that draws `png_path` from the data files in `data_dir`.
std::string gnuplot_script(const Evaluation& evaluation, const std::string& data_dir,
                           const std::string& png_path, const PlotOptions& options);

/// Writes data + script to a temporary folder, runs gnuplot, removes the
/// folder. Errors: gnuplot missing, unwritable output, gnuplot failing
/// (with its message).
Status write_plot(const Evaluation& evaluation, const std::string& png_path,
                  const PlotOptions& options = {});

}  // namespace omnislam::eval
