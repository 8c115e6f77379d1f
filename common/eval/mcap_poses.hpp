// Trajectories from our MCAP recordings: every RigPose on omnislam/rig/pose
// (T_world_rig at trace.exposure_ns). Poses still initialising (no pose yet)
// are left out; lost ones (the optimiser's prediction) are kept, as the
// system published them. Poses are sorted by stamp (a recording may hold
// them in arrival order). Needs the message classes: library
// omnislam::eval_mcap.
#pragma once

#include <string>

#include "common/eval/trajectory_io.hpp"

namespace omnislam::eval {

/// Errors name the file: unreadable, no RigPose on `topic`, a sample that
/// does not decode, a repeated stamp (unless options allow it: the first is kept).
Result<Trajectory> read_mcap_rig_poses(const std::string& path, const ReadOptions& options = {},
                                       const std::string& topic = "omnislam/rig/pose");

/// Makes read_trajectory() read TrajectoryFormat::mcap with read_mcap_rig_poses.
void install_mcap_reader();

}  // namespace omnislam::eval
