// The launcher's progress line while a sequence runs: frames done (RigPose
// on omnislam/rig/pose, one per rig frame) out of the dataset's total, the
// rate, the tracking state, and, with a ground-truth trajectory, the current
// pose error. The error is start-aligned (the estimate's world frame, the rig
// at its first pose, is mapped onto the reference at that pose), so it shows
// drift as it grows; the ATE after the run aligns the whole trajectory.
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include <Eigen/Geometry>

#include "common/eval/start_alignment.hpp"
#include "common/eval/trajectory.hpp"
#include "common/transport/typed.hpp"

namespace omnislam::launch {

class ProgressWatch {
 public:
  /// `total_frames` 0 = unknown; `ground_truth` optional.
  static Result<std::unique_ptr<ProgressWatch>> create(transport::Participant& participant, std::uint64_t total_frames,
                                                       std::optional<eval::Trajectory> ground_truth);
  /// "progress: 120/400 frames (30 %), 14.8 frames/s, TRACKING_METRIC, 412 inliers, pose error 0.081 m";
  /// empty before the first pose.
  std::string line();
  std::uint64_t poses() const;

  /// Frames in a dataset: rows of mav0/cam0/data.csv for a folder, messages
  /// on omnislam/cam/0/image for an MCAP with a summary; 0 when unknown.
  static std::uint64_t count_frames(const std::string& dataset);
  /// <dataset>/groundtruth_tum.txt (what omnislam-simulate writes) if it exists.
  static std::string default_ground_truth(const std::string& dataset);

 private:
  ProgressWatch() = default;
  void on_pose(msg::RigPose&& p);

  mutable std::mutex mutex_;
  std::uint64_t total_ = 0;
  std::optional<eval::Trajectory> gt_;
  std::unique_ptr<transport::Subscriber<msg::RigPose>> sub_;
  std::uint64_t poses_ = 0;
  std::optional<msg::RigPose> last_;
  std::optional<eval::StartAlignment> alignment_;  // of gt_ (which it refers to)
  std::optional<double> error_m_;
  std::int64_t first_ns_ = 0, last_line_ns_ = 0;
  std::uint64_t last_line_poses_ = 0;
};

}  // namespace omnislam::launch
