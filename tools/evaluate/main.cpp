// omnislam-evaluate: ATE (ape) or RPE (rpe) of an estimated trajectory
// against a reference, with evo's definitions. A thin shell over
// omnislam::eval (common/eval); see docs/evaluation.md.
#include <iostream>
#include <optional>
#include <string>

#include <CLI/CLI.hpp>

#include "common/core/cli.hpp"

#include "common/eval/evaluate.hpp"
#include "common/eval/plot.hpp"
#include "common/eval/report.hpp"
#include "common/eval/trajectory_io.hpp"
#ifdef OMNISLAM_EVAL_MCAP
#include <filesystem>

#include "common/dataset/dataset.hpp"
#include "common/eval/mcap_poses.hpp"
#endif

namespace {

using namespace omnislam;
using namespace omnislam::eval;

struct Arguments {
  std::string ref_path, est_path;
  std::string ref_format, est_format;  // "" = detect
  std::string kitti_times;
  std::string align = "none";
  long n_to_align = -1;
  double t_max_diff = 0.01, t_offset = 0.0;
  double delta = 1.0;
  std::string delta_unit = "frames";
  double delta_tol = 0.1;
  bool all_pairs = false, pairs_from_reference = false, allow_duplicates = false;
  std::string pose_relation = "trans";
  std::string json_path, plot_path, plot_x = "time";
};

void add_common_options(CLI::App& command, Arguments& a) {
  command.add_option("REF", a.ref_path,
                     "reference (ground-truth) trajectory file, or a KITTI raw drive folder (its oxts/ "
                     "GPS/IMU poses, carried to the rectified cam0 rig)")
      ->required();
  command.add_option("EST", a.est_path, "estimated trajectory file")->required();
  const auto formats = CLI::IsMember({"tum", "kitti", "euroc", "mcap"});
  command.add_option("--ref-format", a.ref_format, "format of REF (default: from extension/content)")
      ->check(formats);
  command.add_option("--est-format", a.est_format, "format of EST (default: from extension/content)")
      ->check(formats);
  command.add_option("--kitti-times", a.kitti_times,
                     "times file (one time in s per line) for every KITTI input; without it KITTI "
                     "poses are matched by index");
  command.add_flag("--allow-duplicate-stamps", a.allow_duplicates,
                   "keep the first pose of each repeated time stamp instead of failing");
  command.add_option("--align", a.align, "alignment of EST onto REF: none, se3 (Umeyama), sim3 (Umeyama + scale), origin (first pose onto first pose)")
      ->check(CLI::IsMember({"none", "se3", "sim3", "origin"}))
      ->capture_default_str();
  command.add_option("--n-to-align", a.n_to_align, "align on the first N matched poses only (-1: all)")
      ->capture_default_str();
  command.add_option("--t-max-diff", a.t_max_diff, "max time difference of a match, s")->capture_default_str();
  command.add_option("--t-offset", a.t_offset, "time offset added to EST stamps, s")->capture_default_str();
  command.add_option("--pose-relation", a.pose_relation, "trans (m) or rot (angle, deg)")
      ->check(CLI::IsMember({"trans", "rot"}))
      ->capture_default_str();
  command.add_option("--json", a.json_path, "write the result as JSON to this file");
  command.add_option("--plot", a.plot_path, "write a PNG plot to this file (needs gnuplot)");
  command.add_option("--plot-x", a.plot_x, "x axis of the error plot: time or distance")
      ->check(CLI::IsMember({"time", "distance"}))
      ->capture_default_str();
}

void add_rpe_options(CLI::App& command, Arguments& a) {
  command.add_option("--delta", a.delta, "pose pair distance, in --delta-unit")->capture_default_str();
  command.add_option("--delta-unit", a.delta_unit, "frames or m (path length travelled)")
      ->check(CLI::IsMember({"frames", "m"}))
      ->capture_default_str();
  command.add_option("--delta-tol", a.delta_tol,
                     "relative tolerance of the path length for --delta-unit m with --all-pairs")
      ->capture_default_str();
  command.add_flag("--all-pairs", a.all_pairs, "use every start pose instead of consecutive steps");
  command.add_flag("--pairs-from-reference", a.pairs_from_reference,
                   "choose the pose pairs on REF (default, as evo: on EST)");
}

Result<Trajectory> load(const std::string& path, const std::string& format_name, const Arguments& a) {
#ifdef OMNISLAM_EVAL_MCAP
  std::error_code ec;
  if (format_name.empty() && std::filesystem::is_directory(path, ec)) {
    if (!std::filesystem::is_directory(std::filesystem::path(path) / "oxts", ec))
      return fail(path + ": a folder, but not a KITTI raw drive with oxts/ (give a trajectory file)");
    auto gt = dataset::read_kitti_oxts(path);
    if (!gt) return gt.error();
    std::cerr << "omnislam-evaluate: " << path << ": " << gt->poses.size() << " poses from " << gt->source
              << "; world = " << gt->world_frame << "\n";
    Trajectory t{gt->source, true, {}};
    for (const auto& p : gt->poses) t.poses.push_back({p.stamp_ns, p.T_world_rig});
    t.warnings = gt->warnings;
    return t;
  }
#endif
  auto format = format_name.empty() ? detect_format(path) : parse_format(format_name);
  if (!format) return format.error();
  std::optional<std::string> times;
  if (!a.kitti_times.empty()) times = a.kitti_times;
  ReadOptions options;
  options.allow_duplicate_stamps = a.allow_duplicates;
  return read_trajectory(path, *format, times, options);
}

Result<EvaluationConfig> make_config(Metric metric, const Arguments& a) {
  EvaluationConfig config;
  config.metric = metric;
  auto relation = parse_pose_relation(a.pose_relation);
  if (!relation) return relation.error();
  config.relation = *relation;
  auto align = parse_align_mode(a.align);
  if (!align) return align.error();
  config.align = *align;
  config.n_to_align = a.n_to_align;
  config.association.t_max_diff_s = a.t_max_diff;
  config.association.t_offset_s = a.t_offset;
  auto unit = parse_delta_unit(a.delta_unit);
  if (!unit) return unit.error();
  config.rpe.delta = a.delta;
  config.rpe.delta_unit = *unit;
  config.rpe.rel_delta_tol = a.delta_tol;
  config.rpe.all_pairs = a.all_pairs;
  config.rpe.pairs_from_reference = a.pairs_from_reference;
  if (Status s = config.validate(); !s) return s.error();
  return config;
}

Status run(Metric metric, const Arguments& a) {
  auto config = make_config(metric, a);
  if (!config) return config.error();
  auto ref = load(a.ref_path, a.ref_format, a);
  if (!ref) return ref.error();
  auto est = load(a.est_path, a.est_format, a);
  if (!est) return est.error();
  for (const Trajectory* t : {&*ref, &*est})
    for (const std::string& w : t->warnings) std::cerr << "omnislam-evaluate: warning: " << w << "\n";
  auto evaluation = evaluate(*ref, *est, *config);
  if (!evaluation) return evaluation.error();
  std::cout << format_table(*evaluation);
  if (!a.json_path.empty()) {
    if (Status s = write_json(*evaluation, a.json_path); !s) return s;
    std::cout << "  json       " << a.json_path << "\n";
  }
  if (!a.plot_path.empty()) {
    PlotOptions plot;
    plot.x_is_distance = a.plot_x == "distance";
    if (Status s = write_plot(*evaluation, a.plot_path, plot); !s) return s;
    std::cout << "  plot       " << a.plot_path << "\n";
  }
  return ok_status();
}

}  // namespace

int main(int argc, char** argv) {
#ifdef OMNISLAM_EVAL_MCAP
  install_mcap_reader();
#endif
  CLI::App app{
      "omnislam-evaluate: absolute (ape) and relative (rpe) pose error of an estimated trajectory\n"
      "against a reference, with the definitions of evo (evo_ape / evo_rpe) and the TUM RGB-D\n"
      "benchmark. Formats: tum, kitti (+ --kitti-times), euroc (ground-truth CSV).\n"
      "Example: omnislam-evaluate ape KITTI_00_gt.txt KITTI_00_ORB.txt --align se3 --json ate.json\n"
      "Definitions: docs/evaluation.md"};
  app.require_subcommand(1);
  Arguments args;
  CLI::App* ape = app.add_subcommand("ape", "absolute pose error (ATE): per matched pose, after alignment");
  CLI::App* rpe = app.add_subcommand("rpe", "relative pose error: per pose pair (delta frames or metres)");
  add_common_options(*ape, args);
  add_common_options(*rpe, args);
  add_rpe_options(*rpe, args);
  if (auto rc = omnislam::cli::parse(app, argc, argv)) return *rc;

  const Status status = run(ape->parsed() ? Metric::ape : Metric::rpe, args);
  if (!status) {
    std::cerr << "omnislam-evaluate: error: " << status.message() << "\n";
    return 1;
  }
  return 0;
}
