// Readers for trajectory files: TUM, KITTI (+ optional times file), EuRoC
// ground-truth CSV. Every reader checks its input and returns an error that
// names the file and line ("gt.txt:12: expected 8 numbers, got 7").
//
// Our MCAP recordings (RigPose on omnislam/rig/pose) need the message
// classes, which this library does not link: omnislam::eval_mcap
// (common/eval/mcap_poses.hpp) reads them and install_mcap_reader() plugs it
// into read_trajectory(); without it `mcap` is a clear error.
#pragma once

#include <optional>
#include <string>

#include "common/core/result.hpp"
#include "common/eval/trajectory.hpp"

namespace omnislam::eval {

enum class TrajectoryFormat {
  tum,    ///< "t tx ty tz qx qy qz qw", t in s, whitespace separated
  kitti,  ///< 12 numbers per line: row-major 3x4 [R|t]; times in a separate file
  euroc,  ///< CSV "t[ns], px, py, pz, qw, qx, qy, qz[, ...]" (>= 8 columns)
  mcap,   ///< our recordings, RigPose topic (needs omnislam::eval_mcap, see above)
};

struct ReadOptions {
  /// A stamp equal to the one before is an error by default. When allowed,
  /// the first pose of each stamp is kept and the repeats are dropped (and
  /// counted): the pose evo's nearest-stamp association would pick.
  bool allow_duplicate_stamps = false;
};

/// "tum", "kitti", "euroc", "mcap".
const char* to_string(TrajectoryFormat format);
/// Parses a format name (as on the command line); error names the bad value.
Result<TrajectoryFormat> parse_format(const std::string& name);

/// Guesses the format: extension first (.csv -> euroc, .mcap -> mcap), then
/// the first data line (12 numbers -> kitti, 8 -> tum, commas -> euroc).
Result<TrajectoryFormat> detect_format(const std::string& path);

/// TUM RGB-D format. Lines starting with '#' and blank lines are skipped.
Result<Trajectory> read_tum(const std::string& path, const ReadOptions& options = {});
/// KITTI odometry poses; without `times_path` the trajectory has no stamps
/// (association by index), with it line k of the times file (seconds) is the
/// stamp of pose k and both files must have the same number of lines.
Result<Trajectory> read_kitti(const std::string& path,
                              const std::optional<std::string>& times_path = std::nullopt,
                              const ReadOptions& options = {});
/// EuRoC state_groundtruth_estimate0/data.csv (or any CSV with the same
/// first 8 columns; the rest is ignored). Quaternion order w x y z, time ns.
Result<Trajectory> read_euroc(const std::string& path, const ReadOptions& options = {});

/// The MCAP reader read_trajectory() uses (installed by omnislam::eval_mcap).
using McapTrajectoryReader = Result<Trajectory> (*)(const std::string& path, const ReadOptions& options);
void set_mcap_trajectory_reader(McapTrajectoryReader reader);

/// Reads `path` in `format`; `kitti_times` is used only for KITTI.
Result<Trajectory> read_trajectory(const std::string& path, TrajectoryFormat format,
                                   const std::optional<std::string>& kitti_times = std::nullopt,
                                   const ReadOptions& options = {});

/// Reads `path` in the format detect_format() finds (a reference trajectory
/// shown beside a run: the launcher's progress line, the live view).
Result<Trajectory> read_trajectory(const std::string& path);

}  // namespace omnislam::eval
