// The pose optimiser service without the transport: SelectedFeatures in,
// TrackingFeedback + RigPose (+ Keyframe, MapPoints) out, counters and
// warnings through a NodeSink. main.cpp wires it to DDS; tests drive the same
// class in-process, so "in-process == over DDS" compares this class's output
// with the service's. Wraps estimation::PanoramicOdometry as it is.
//
// Conventions (docs/pose-optimiser.md):
// - Every usable frame gets an output, also when lost (state LOST, the
//   odometry's prediction) or when the odometry fails on it (state LOST, the
//   last published pose held). nullopt only for a frame that cannot be used
//   at all: no rig yet, a stamp (trace.exposure_ns) equal to or before the
//   previous frame's.
// - MapPoint.id = feature id; feature id 0 (camera 0, first feature) is
//   published as kMapPointIdOfFeatureZero (~0: camera 255, which no rig has).
// - A new calibration with other extrinsics restarts the map; the trajectory
//   stays continuous: the new odometry's world (its rig at its initialising
//   frame) is anchored at the constant-velocity prediction from the last two
//   published poses (T_world_odom), so poses, keyframes and map points keep the
//   old world frame. map_version and keyframe_id keep increasing.
// - A new process continuing a killed one's trajectory (resume(), the
//   state file of main.cpp, resume_state.hpp) is a map restart too: frames
//   up to the last one its predecessor posed are skipped, the new map is
//   anchored at the prediction from the saved poses, and its poses carry
//   the anchor's covariance (published DEGRADED while that is beyond the
//   odometry's noise gates).
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include <Eigen/Geometry>

#include "common/camera/rig.hpp"
#include "common/core/node_sink.hpp"
#include "common/core/result.hpp"
#include "common/core/time.hpp"
#include "common/msg/messages.hpp"
#include "fusion/estimation/panoramic_odometry.hpp"
#include "fusion/estimation/world_anchor.hpp"
#include "services/pose_optimiser/resume_state.hpp"

namespace omnislam::optimiser {

using NodeSink = omnislam::NodeSink;

/// MapPoint.id / KeyframeObservation.map_point_id for feature id 0 (ids must be > 0).
inline constexpr std::uint64_t kMapPointIdOfFeatureZero = ~std::uint64_t{0};
inline std::uint64_t map_point_id(std::uint64_t feature_id) {
  return feature_id == 0 ? kMapPointIdOfFeatureZero : feature_id;
}
/// A bearing whose norm differs from 1 by more than this is rejected.
inline constexpr double kMaxBearingNormError = 1e-3;

struct OptimiserOutput {
  msg::RigPose pose;
  msg::TrackingFeedback feedback;
  std::optional<msg::Keyframe> keyframe;      ///< when this frame is a keyframe
  std::optional<msg::MapPoints> map_points;   ///< when the map changed
  /// The tracking state changed with this frame; `note` says from what to what and why.
  bool state_changed = false;
  std::string note;
};

/// msg::TrackingState for an odometry status (tracking without metric scale -> UP_TO_SCALE).
msg::TrackingState to_msg_state(estimation::TrackingStatus status, bool metric);

class OptimiserNode {
 public:
  struct Options {
    estimation::OdometryOptions odometry;
    /// MapPoints: a full snapshot on the first change (and after a map
    /// restart), then whenever this many map versions passed since the last
    /// full one; otherwise only the changed points and removed_ids. >= 1 (1 = always full).
    std::uint32_t map_snapshot_every = 20;
    std::string stage = "optimiser";  ///< Trace stage name
    /// resume(): the saved state is continued only when the first frame's
    /// stamp is within this of the saved last stamp (either side) [s]; else
    /// the data is another run's and a new trajectory starts. > 0.
    double resume_max_gap_s = 10.0;

    Status validate() const;  ///< names the bad key (optimiser.map_snapshot_every, odometry.*)
  };

  OptimiserNode(Options options, NodeSink sink);

  /// (Re)creates the odometry. The first rig, or one whose cameras' T_rig_cam
  /// differ from the current ones, starts a new map (warned, counted in
  /// map_restarts); the same extrinsics again keep the map (the odometry only
  /// uses the extrinsics: bearings come in already unprojected).
  Status set_rig(const Rig& rig);
  bool ready() const { return odometry_.has_value(); }

  /// nullopt only for an input that cannot be used at all (duplicate or
  /// out-of-order stamp, no rig yet) — counted and warned; every other frame
  /// gets an output, also when lost.
  std::optional<OptimiserOutput> on_selected(const msg::SelectedFeatures& m);

  /// Continue the trajectory a previous process published (its saved
  /// state), decided at the first frame: within options.resume_max_gap_s of
  /// s.last_stamp_ns it is continued (counted in `resumed`, warned), frames
  /// at or before s.last_stamp_ns are skipped (counted in
  /// `frames_already_posed`, nullopt); otherwise it is dropped (counted in
  /// `resume_rejected`, warned) and a new trajectory starts. Before the first frame only.
  void resume(ResumeState s);
  /// What a successor needs to continue after the last output (nullopt
  /// before the first one); written_unix_ns is left 0 for the caller.
  std::optional<ResumeState> resume_state() const;

  /// What a full MapPoints snapshot of the current map would hold (sorted by id; does not publish).
  std::vector<msg::MapPoint> map_snapshot() const;
  /// T_world_odom: the anchor of the current odometry's world in the published world.
  const Eigen::Isometry3d& anchor() const { return anchor_.T_world_odom(); }
  /// Counter totals and gauge values as reported to the sink.
  const std::map<std::string, std::uint64_t>& counters() const { return counters_; }
  const estimation::PanoramicOdometry* odometry() const { return odometry_ ? &*odometry_ : nullptr; }

 private:
  void bump(const std::string& counter, std::uint64_t n = 1);       ///< NodeSink::count (adds)
  void set_gauge(const std::string& name, std::uint64_t value);     ///< NodeSink::gauge (sets)
  msg::MapPoint to_msg_point(const estimation::OdometryMapPoint& mp) const;
  std::optional<msg::MapPoints> map_update(TimeNs stamp);
  void update_descriptors(const std::vector<estimation::FrameFeature>& features);
  void start_resumed(TimeNs stamp, std::uint64_t frame_seq);  ///< the first frame after resume()
  /// The odometry refined the extrinsics: counted, and said now and then.
  void report_extrinsics(TimeNs stamp);

  Options options_;
  NodeSink sink_;
  std::optional<estimation::PanoramicOdometry> odometry_;
  estimation::RigExtrinsics T_rig_cam_;
  std::map<std::string, std::uint64_t> counters_;
  std::optional<TimeNs> last_extrinsics_report_;  // the last time report_extrinsics() said the values
  std::optional<TimeNs> last_stamp_;
  std::int64_t frames_ = 0;
  // Continuity across map restarts.
  estimation::WorldAnchor anchor_;  // T_world_odom and the prediction it is anchored at
  std::uint64_t map_version_offset_ = 0;   // published version = offset + odometry version
  std::uint64_t odom_map_version_ = 0;     // the odometry's version last seen
  std::uint64_t next_keyframe_id_ = 1;
  std::optional<msg::TrackingState> state_;
  std::uint64_t last_frame_seq_ = 0;
  std::uint64_t last_pose_version_ = 0;      // RigPose.map_version of the last output
  std::optional<ResumeState> resume_pending_;  // until the first frame
  std::optional<TimeNs> skip_until_stamp_;     // resumed: frames up to the predecessor's last are skipped
  std::int64_t lost_since_frame_ = -1;
  // MapPoints bookkeeping: what subscribers have (after the last message).
  std::unordered_map<std::uint64_t, msg::MapPoint> published_;  // by MapPoint.id
  bool need_full_snapshot_ = true;
  std::uint64_t last_full_version_ = 0;
  std::uint64_t last_published_version_ = 0;
  // Representative ORB descriptors: frozen once the feature is a map point,
  // the newest one before (pruned when unseen for a while).
  struct Descriptor {
    std::array<std::uint8_t, 32> bytes{};
    std::int64_t last_frame = 0;
  };
  std::unordered_map<std::uint64_t, Descriptor> descriptors_;
};

}  // namespace omnislam::optimiser
