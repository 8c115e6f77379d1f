// ResumeState: what a restarted pose optimiser needs to continue the
// trajectory its killed predecessor published (docs/pose-optimiser.md,
// "Restart: continuing the trajectory").
//
// The DDS data of a dead process (its transient-local poses) is gone with
// its writers, so the node's continuity state is kept in a small text file
// beside the process: written after every frame (write to a temporary file,
// then rename: a reader sees the old or the new file, never half of one),
// read at start, removed on a clean stop. A kill -9 leaves it behind; a
// power loss may lose the last frames' updates (no fsync per frame).
//
// File format (text, one key per line, in this order; poses as
// "tx ty tz qw qx qy qz", numbers with 17 significant digits):
//   omnislam-pose-optimiser-state 1
//   written_unix_ns <int64>            wall clock when written
//   session <id>                       the writer's session (no spaces; see parent_process_session)
//   last_stamp_ns <int64>              trace.exposure_ns of the last posed frame
//   last_frame_seq <uint64>
//   state <int>                        msg::TrackingState of that pose
//   map_version <uint64>               its RigPose.map_version
//   next_keyframe_id <uint64>
//   T_world_rig <pose>                 the last published pose
//   recent_covariance <36 numbers>     the newer one's published covariance (row-major, right perturbation)
//   recent <n> [<stamp_ns> <pose>]...  the last n (0..2) published poses that feed the prediction
//                                      (all but initialising ones), older first (WorldAnchor)
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "common/core/result.hpp"
#include "common/core/time.hpp"
#include "common/msg/messages.hpp"
#include "fusion/estimation/se3.hpp"

namespace omnislam::optimiser {

struct ResumeState {
  TimeNs written_unix_ns = 0;
  std::string session = "-";  ///< non-empty, no whitespace
  TimeNs last_stamp_ns = 0;
  std::uint64_t last_frame_seq = 0;
  msg::TrackingState state = msg::TRACKING_INITIALISING;
  std::uint64_t map_version = 0;
  std::uint64_t next_keyframe_id = 1;
  Eigen::Isometry3d T_world_rig = Eigen::Isometry3d::Identity();
  estimation::Matrix6d recent_covariance = estimation::Matrix6d::Zero();  ///< of recent.back()
  std::vector<std::pair<TimeNs, Eigen::Isometry3d>> recent;  ///< (stamp_ns, T_world_rig), older first, at most 2
  // No operator==: Eigen::Isometry3d has none (a defaulted one is deleted,
  // clang -Wdefaulted-function-deleted), and poses read back from the file
  // compare with a tolerance (tests/optimiser/test_resume.cpp expect_same).
};

/// Writes `path` atomically (path + ".tmp", then rename). The error names the file.
Status write_resume_state(const std::string& path, const ResumeState& s);

/// Reads `path`. Errors name the file and the problem (cannot open, wrong
/// header, a missing or bad key, a non-finite number, a pose that is not rigid).
Result<ResumeState> read_resume_state(const std::string& path);

/// Whether a state read at start may be continued at all (the first
/// frame's stamp is checked later, OptimiserNode::resume): written by the
/// same session, at most max_age_s before now_unix_ns. The error says why not.
Status check_resume_start(const ResumeState& s, const std::string& session, TimeNs now_unix_ns, double max_age_s);

/// The default session: the parent process, "ppid-<pid>-<start time in clock ticks>"
/// (/proc/<ppid>/stat): a launcher restarting a service keeps it, a new launch
/// does not. "ppid-<pid>" when the start time cannot be read.
std::string parent_process_session();

}  // namespace omnislam::optimiser
