// PNG plots of an Evaluation, drawn by gnuplot (Debian: gnuplot-nox) run as a
// child process on a generated script: left the trajectories seen from above
// (the plane of the two largest extents, equal scales, the estimate drawn as
// a line coloured by its error, as evo does), right the error over time or
// distance (tools/run-demo: ate.png over time, rpe.png over distance).
#pragma once

#include <array>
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

/// The top view's frame: its axes (top_view_axes), equal ranges on both
/// (one scale: the larger extent of reference and estimate plus 3 % on each
/// side, at least 1 m) and the tick step (1, 2 or 5 x 10^k m, at most
/// `max_ticks` steps across).
struct TopView {
  int axis_x = 0, axis_y = 1;
  std::array<double, 2> x_range{}, y_range{};
  double step_m = 1.0;
};
TopView top_view(const Evaluation& evaluation, int max_ticks = 8);
/// The smallest of 1, 2, 5 x 10^k that divides `span` into at most `max_ticks` steps.
double nice_step(double span, int max_ticks);

/// The gnuplot script that draws `png_path` from the data files in `data_dir`.
std::string gnuplot_script(const Evaluation& evaluation, const std::string& data_dir,
                           const std::string& png_path, const PlotOptions& options);

/// Writes data + script to a temporary folder, runs gnuplot, removes the
/// folder. Errors: gnuplot missing, unwritable output, gnuplot failing
/// (with its message).
Status write_plot(const Evaluation& evaluation, const std::string& png_path,
                  const PlotOptions& options = {});

}  // namespace omnislam::eval
