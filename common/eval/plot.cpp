#include "common/eval/plot.hpp"

#include <unistd.h>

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

std::string gnuplot_script(const Evaluation& e, const std::string& data_dir, const std::string& png_path,
                           const PlotOptions& options) {
  const auto [a, b] = top_view_axes(e);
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
  // Left: top view.
  s << "set title 'trajectories, top view (" << axis_name(a) << "-" << axis_name(b) << ")'\n";
  s << "set size ratio -1\nset grid\nset key top left box opaque\n";
  s << "set xlabel '" << axis_name(a) << " (m)'\nset ylabel '" << axis_name(b) << " (m)'\n";
  s << "set cblabel " << quoted(label) << "\n";
  s << "plot " << traj << " using 1:2 with lines lw 2 lc rgb 'gray30' dashtype 2 title 'reference', \\\n"
    << "     " << traj << " using 3:4 with lines lw 1 lc rgb '#b0b0b0' title "
    << quoted(e.config.align == AlignMode::none ? "estimate" : "estimate (aligned)") << ", \\\n"
    << "     " << err << " using 4:5:3 with points pt 7 ps 0.4 lc palette notitle\n";
  // Right: error over time or distance, with rmse / mean / median.
  // Without time stamps (KITTI matched by index) "time" becomes the pose index.
  const bool by_index = !options.x_is_distance && !e.association.by_time;
  const int x_column = options.x_is_distance ? 2 : by_index ? 6 : 1;
  const char* x_name = options.x_is_distance ? "distance" : by_index ? "pose index" : "time";
  s << "set size noratio\nset title " << quoted(label + " over " + x_name) << "\nset key top right box opaque\n";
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
