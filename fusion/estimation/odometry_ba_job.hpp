// Internal to PanoramicOdometry: a local bundle adjustment on a copy of the
// keyframe window, run in a worker thread (or in place), applied at the next
// keyframe (odometry_keyframes.cpp).
#pragma once

#include <cstdint>
#include <thread>
#include <unordered_set>
#include <vector>

#include "fusion/estimation/local_ba.hpp"
#include "fusion/estimation/panoramic_odometry.hpp"

namespace omnislam::estimation {

struct PanoramicOdometry::BaJob {
  RigExtrinsics T_rig_cam;
  LocalBaOptions options;
  std::vector<BaKeyframe> kfs;  // optimised in place
  std::vector<TimeNs> kf_stamps;
  std::vector<BaPoint> pts;     // optimised in place
  std::vector<Eigen::Vector3d> p_snapshot;
  std::vector<std::uint64_t> point_ids;
  std::vector<BaObservation> obs;
  std::unordered_set<std::uint64_t> ids_at_snapshot;
  Eigen::Isometry3d T_newest_snapshot = Eigen::Isometry3d::Identity();
  Result<LocalBaResult> result = fail("local_ba: not run");
  std::thread thread;

  void run() { result = local_bundle_adjust(&kfs, &pts, obs, T_rig_cam, options); }
  ~BaJob() {
    if (thread.joinable()) thread.join();
  }
};

}  // namespace omnislam::estimation
