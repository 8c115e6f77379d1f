// The depth registration service without the transport: message in, message
// out, counters and warnings through a small sink. main.cpp wires it to DDS;
// tests drive the same class in-process, so "in-process == over DDS" is a
// comparison of this class's output with the service's.
//
// Early feature sets: a FeatureSet whose exposure is later than the end of
// every kept sweep waits (at most wait_for_scan_ns, steady clock) for the
// scan that covers it; when that time passes, it is answered with the
// closest scan there is (or STALE_SCAN). All other sets are answered at once.
//
// Pose wait (pose_wait_ns > 0, lockstep): once any RigPose has been seen, a
// FeatureSet also waits (at most pose_wait_ns) until the pose of the frame
// before it (the newest frame answered earlier) is in, so that the motion
// compensation uses the same poses as in-process whatever the order in which
// DDS delivers the pose and the next frame's features (measured: with the
// replayer's read-ahead the features of frame k came before the pose of
// frame k-1 now and then, and a lockstep run differed from the in-process one).
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/camera/rig.hpp"
#include "common/core/node_sink.hpp"
#include "common/core/result.hpp"
#include "common/msg/messages.hpp"
#include "fusion/depth/depth_registrar.hpp"

namespace omnislam::depth {

/// Where the node reports (Health in the service, a recorder in tests).
using NodeSink = omnislam::NodeSink;

/// msg::PointCloud -> LidarScan (after msg::validate; fails naming the topic).
Result<LidarScan> scan_from_msg(const msg::PointCloud& m, const std::string& what);
/// FeatureSet bearings as given (invalid ones are judged by the registrar).
std::vector<Eigen::Vector3f> bearings_from_msg(const msg::FeatureSet& m);
/// The DepthSet for `in` (same trace plus a stage `stage`, camera, order).
msg::DepthSet depth_set_to_msg(const msg::FeatureSet& in, const FrameDepth& d, const std::string& stage,
                               TimeNs stage_stamp_ns);
msg::DepthStatus to_msg(DepthStatus s);

class DepthNode {
 public:
  struct Options {
    DepthConfig depth;
    std::int64_t wait_for_scan_ns = 120'000'000;
    bool use_poses = true;          ///< feed RigPose messages to the pose history
    /// Wait this long at most for the previous frame's pose (see above) [ns]; 0 = never wait.
    std::int64_t pose_wait_ns = 0;
    std::string stage = "depth";    ///< Trace stage name
  };

  DepthNode(Options options, NodeSink sink);

  /// A new calibration (the registrar is rebuilt; kept scans and poses are dropped).
  Status set_rig(const Rig& rig);
  bool ready() const { return registrar_ != nullptr; }
  int num_cameras() const { return registrar_ ? registrar_->num_cameras() : 0; }

  void on_scan(const msg::PointCloud& m);
  void on_pose(const msg::RigPose& m);
  /// Returns the DepthSets that are now due (this one, or earlier waiting ones).
  std::vector<msg::DepthSet> on_features(const msg::FeatureSet& m, TimeNs steady_now_ns);
  /// Answers waiting sets whose wait has run out, or that a scan now covers.
  std::vector<msg::DepthSet> poll(TimeNs steady_now_ns);
  std::size_t waiting() const { return pending_.size(); }

 private:
  struct Pending {
    msg::FeatureSet set;
    TimeNs arrived_ns;
  };
  msg::DepthSet answer(const msg::FeatureSet& m);
  /// The set still waits for the pose of the frame before it.
  bool needs_pose(const msg::FeatureSet& set, TimeNs arrived_ns, TimeNs steady_now_ns);

  Options options_;
  NodeSink sink_;
  std::unique_ptr<DepthRegistrar> registrar_;
  std::deque<Pending> pending_;
  std::optional<TimeNs> latest_pose_ns_;   ///< exposure of the newest pose seen
  std::deque<TimeNs> answered_;            ///< exposures answered lately (ascending, a few)
  std::optional<std::uint64_t> stale_since_frame_;  ///< the LiDAR silent (no scan within max_scan_age_ns) since this frame
  bool warned_not_deskewed_ = false;       ///< the depth_sets_not_deskewed warning was given
};

}  // namespace omnislam::depth
