#include "common/eval/plot.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <iomanip>
#include <sstream>

#include "common/eval/report.hpp"

namespace omnislam::eval {
namespace fs = std::filesystem;

Result<std::string> find_program(const std::string& program) {
  const std::string install_hint =
      " (install the Debian package gnuplot-nox, e.g. with tools/setup-deps, or leave out --plot)";
  if (program.find('/') != std::string::npos) {
    if (::access(program.c_str(), X_OK) == 0) return program;
    return fail(program + ": not found or not executable" + install_hint);
  }
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path ? path : "");
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    if (dir.empty()) continue;
    const std::string candidate = dir + "/" + program;
    if (::access(candidate.c_str(), X_OK) == 0) return candidate;
  }
  return fail("'" + program + "' not found on PATH" + install_hint);
}

std::pair<int, int> top_view_axes(const Evaluation& evaluation) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::max());
  Eigen::Vector3d hi = -lo;
  for (const auto& T : evaluation.pairs.T_world_ref) {
    lo = lo.cwiseMin(T.translation());
    hi = hi.cwiseMax(T.translation());
  }
  const Eigen::Vector3d extent = hi - lo;
  int smallest = 0;
  extent.minCoeff(&smallest);
  const int a = smallest == 0 ? 1 : 0;
  const int b = smallest == 2 ? 1 : 2;
  return {a, b};
}

namespace {

const char* axis_name(int axis) { return axis == 0 ? "x" : axis == 1 ? "y" : "z"; }

std::string error_label(const Evaluation& e) {
  return std::string(e.config.metric == Metric::ape ? "APE" : "RPE") + " (" + e.unit() + ")";
}

Status write_data(const Evaluation& e, const fs::path& dir) {
  const auto [a, b] = top_view_axes(e);
  std::ofstream traj(dir / "trajectories.dat");
  traj << std::setprecision(10);
  for (std::size_t k = 0; k < e.pairs.size(); ++k) {
    const auto& p_ref = e.pairs.T_world_ref[k].translation();
    const auto& p_est = e.pairs.T_world_est[k].translation();
    traj << p_ref(a) << ' ' << p_ref(b) << ' ' << p_est(a) << ' ' << p_est(b) << '\n';
  }
  std::ofstream err(dir / "errors.dat");
  err << std::setprecision(10);
  for (std::size_t k = 0; k < e.errors.size(); ++k) {
    const std::size_t pose = e.config.metric == Metric::ape ? k : e.rpe_index_pairs[k].second;
    const auto& p_est = e.pairs.T_world_est[pose].translation();
    err << e.seconds_from_start[k] << ' ' << e.distances_from_start[k] << ' ' << e.errors[k] << ' '
        << p_est(a) << ' ' << p_est(b) << ' ' << pose << '\n';
  }
  if (!traj || !err) return fail(dir.string() + ": cannot write plot data");
  return ok_status();
}

/// gnuplot single-quoted string; only a quote itself cannot appear.
std::string quoted(const std::string& s) { return "'" + s + "'"; }

}  // namespace

double nice_step(double span, int max_ticks) {
  if (!(span > 0.0) || !std::isfinite(span) || max_ticks < 1) return 1.0;
  const double raw = span / max_ticks;
  const double decade = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * decade >= raw) return m * decade;
  return 10.0 * decade;
}

TopView top_view(const Evaluation& evaluation, int max_ticks) {
  const auto [a, b] = top_view_axes(evaluation);
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(std::numeric_limits<double>::max());
  Eigen::Vector2d hi = -lo;
  for (const auto* poses : {&evaluation.pairs.T_world_ref, &evaluation.pairs.T_world_est}) {
    for (const auto& T : *poses) {
      const Eigen::Vector2d p(T.translation()(a), T.translation()(b));
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
  }
  TopView v;
  v.axis_x = a;
  v.axis_y = b;
  if (!(lo.array() <= hi.array()).all()) lo = hi = Eigen::Vector2d::Zero();  // no poses
  const Eigen::Vector2d centre = 0.5 * (lo + hi);
  // One scale for both axes: the larger extent plus 3 % on each side, at
  // least 1 m; ticks at multiples of a 1-2-5 step.
  const double half = std::max(0.5, 0.53 * (hi - lo).maxCoeff());
  v.step_m = nice_step(2.0 * half, max_ticks);
  v.x_range = {centre(0) - half, centre(0) + half};
  v.y_range = {centre(1) - half, centre(1) + half};
  return v;
}

std::string gnuplot_script(const Evaluation& e, const std::string& data_dir, const std::string& png_path,
                           const PlotOptions& options) {
  const TopView view = top_view(e);
  const int a = view.axis_x, b = view.axis_y;
  const std::string traj = quoted(data_dir + "/trajectories.dat");
  const std::string err = quoted(data_dir + "/errors.dat");
  const std::string label = error_label(e);
  std::ostringstream s;
  s << std::setprecision(10);
  s << "set terminal pngcairo size " << options.width_px << "," << options.height_px
    << " noenhanced font ',10'\n";
  s << "set output " << quoted(png_path) << "\n";
  s << "set palette defined (0 'blue', 1 'green', 2 'yellow', 3 'red')\n";
  s << "set multiplot layout 1,2 title " << quoted(title(e) + "  |  rmse " + std::to_string(e.stats.rmse) + " " +
                                                   e.unit() + ", matched " + std::to_string(e.association.size()))
    << "\n";
  // Left: top view, the plane of the two largest extents, one scale on both
  // axes (square ranges on whole ticks), the estimate coloured by its error.
  // The legend is the title: a key would hide part of the trajectory or
  // overprint the axis label.
  const std::string estimate = e.config.align == AlignMode::none ? "estimate" : "estimate (aligned)";
  s << "set title " << quoted(std::string("top view (") + axis_name(a) + "-" + axis_name(b) +
                              "): reference dashed grey, " + estimate + " coloured by " + label)
    << "\n";
  s << "set size ratio -1\nset grid\nunset key\n";
  s << "set xrange [" << view.x_range[0] << ":" << view.x_range[1] << "]\n";
  s << "set yrange [" << view.y_range[0] << ":" << view.y_range[1] << "]\n";
  s << "set xtics " << view.step_m << "\nset ytics " << view.step_m << "\nset format x '%g'\nset format y '%g'\n";
  s << "set xlabel '" << axis_name(a) << " (m)'\nset ylabel '" << axis_name(b) << " (m)'\n";
  s << "set cblabel " << quoted(label) << "\n";
  s << "plot " << traj << " using 1:2 with lines lw 2 lc rgb 'gray30' dashtype 2 title 'reference', \\\n"
    << "     " << err << " using 4:5:3 with lines lw 2.5 lc palette title " << quoted(estimate) << "\n";
  s << "set autoscale x\nset autoscale y\nset xtics autofreq\nset ytics autofreq\n";
  // Right: error over time or distance, with rmse / mean / median.
  // Without time stamps (KITTI matched by index) "time" becomes the pose index.
  const bool by_index = !options.x_is_distance && !e.association.by_time;
  const int x_column = options.x_is_distance ? 2 : by_index ? 6 : 1;
  const char* x_name = options.x_is_distance ? "distance" : by_index ? "pose index" : "time";
  s << "set size noratio\nset title " << quoted(label + " over " + x_name) << "\nset key inside top right box opaque\n";
  s << "set xlabel '"
    << (options.x_is_distance ? "distance travelled (m)" : by_index ? "pose index" : "time from start (s)") << "'\n";
  s << "set ylabel " << quoted(label) << "\nunset colorbox\n";
  s << "plot " << err << " using " << x_column << ":3:3 with lines lw 1.5 lc palette title " << quoted(label)
    << ", \\\n"
    << "     " << e.stats.rmse << " with lines lc rgb 'black' lw 1.5 title 'rmse', \\\n"
    << "     " << e.stats.mean << " with lines lc rgb 'dark-red' dashtype 2 title 'mean', \\\n"
    << "     " << e.stats.median << " with lines lc rgb 'dark-blue' dashtype 3 title 'median'\n";
  s << "unset multiplot\nset output\n";
  return s.str();
}

Status write_plot(const Evaluation& evaluation, const std::string& png_path, const PlotOptions& options) {
  auto gnuplot = find_program(options.gnuplot);
  if (!gnuplot) return gnuplot.error();
  std::error_code ec;
  const fs::path png = fs::absolute(png_path, ec);
  if (ec || png_path.find('\'') != std::string::npos || gnuplot->find('\'') != std::string::npos)
    return fail(png_path + ": plot path must not contain a single quote");
  {
    std::ofstream probe(png);
    if (!probe) return fail(png_path + ": cannot open for writing");
  }
  std::string dir_template = (fs::temp_directory_path() / "omnislam-eval-plot-XXXXXX").string();
  if (::mkdtemp(dir_template.data()) == nullptr) return fail("cannot create a temporary folder for the plot");
  const fs::path dir(dir_template);
  Status status = write_data(evaluation, dir);
  if (status) {
    std::ofstream script(dir / "plot.gp");
    script << gnuplot_script(evaluation, dir.string(), png.string(), options);
    if (!script) status = fail((dir / "plot.gp").string() + ": cannot write gnuplot script");
  }
  if (status) {
    const std::string log = (dir / "gnuplot.log").string();
    const std::string command =
        "'" + *gnuplot + "' '" + (dir / "plot.gp").string() + "' > '" + log + "' 2>&1";
    const int rc = std::system(command.c_str());
    if (rc != 0) {
      std::ifstream in(log);
      std::stringstream text;
      text << in.rdbuf();
      status = fail("gnuplot failed (exit status " + std::to_string(rc) + ") drawing " + png_path + ": " +
                    text.str());
    }
  }
  fs::remove_all(dir, ec);
  return status;
}

}  // namespace omnislam::eval
