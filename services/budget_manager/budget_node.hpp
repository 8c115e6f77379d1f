// The feature-budget manager service without the transport: FeatureSets,
// DepthSets and the optimiser's TrackingFeedback in; per frame one
// SelectedFeatures (for the optimiser) and one BudgetQuota (for the
// trackers) out; counters and warnings through a NodeSink. main.cpp wires it
// to DDS; tests and the in-process pipeline drive the same class, so "over
// DDS == in-process" is a comparison of this class's output.
//
// Frame assembly: a frame is one exposure stamp (trace.exposure_ns). It is
// complete when every rig camera's FeatureSet is in and, when the rig has a
// LiDAR and expect_depth is on, every camera's DepthSet (a DepthSet rejected
// as malformed counts as in: that camera goes on without depth). A frame is
// emitted when complete, or when its wait (steady clock, from its first
// input) runs out with what it has (frames_incomplete, a warning naming the
// missing cameras), or when more than max_pending_frames frames wait (the
// oldest goes). Frames are emitted in stamp order; inputs for a frame at or
// before the last emitted one are late (dropped, late_inputs).
//
// The wait adapts to the stages (adaptive_wait): it is wait_margin x the
// longest assembly time (first to last input of a frame, late inputs
// included) of the last kAssemblyWindow frames, clamped to [frame_wait_ns,
// max_frame_wait_ns]; max_frame_wait_ns until a first frame was seen. So a
// frame is not cut short because full-size trackers answer after a fixed
// 150 ms, and a camera that is gone costs only about twice the others'
// spread per frame. Gauge frame_wait_ms: the wait now.
//
// Silent cameras: a camera whose FeatureSet (or, with depth expected, whose
// DepthSet) was missing from silent_after_frames emitted frames in a row is
// silent for that input: frames no longer wait for it (a warning names it,
// cameras_silenced), so a rig camera that has no data, or a dead tracker,
// costs a few waits and not one per frame; its next input of that kind
// makes frames wait for it again (a note, cameras_back).
//
// Feedback: once any TrackingFeedback has been seen and feedback_wait_ns >
// 0, a complete frame waits (via poll) until feedback for the previously
// emitted frame has arrived, or feedback_wait_ns after it became complete
// (feedback_timeouts). The selection uses only feedback already received.
//
// Determinism: the same sequence of calls (with the same steady_now_ns
// arguments) gives the same outputs; only Trace stage stamps (wall clock) differ.
#pragma once

#include <cstdint>
#include <array>
#include <deque>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "common/camera/rig.hpp"
#include "common/core/node_sink.hpp"
#include "common/core/result.hpp"
#include "common/core/time.hpp"
#include "common/msg/messages.hpp"
#include "fusion/budget/budget_config.hpp"
#include "fusion/budget/budget_manager.hpp"

namespace omnislam::budget {

using NodeSink = omnislam::NodeSink;

struct BudgetOutput {
  msg::SelectedFeatures selected;
  msg::BudgetQuota quota;
};

class BudgetNode {
 public:
  struct Options {
    BudgetConfig budget;
    /// With a LiDAR in the rig, a frame is complete only with every camera's DepthSet.
    bool expect_depth = true;
    /// An incomplete frame is emitted this long after its first input [ns,
    /// steady clock]; with adaptive_wait the least wait. >= 0.
    std::int64_t frame_wait_ns = 150'000'000;
    /// The wait follows the measured assembly time (see above); false: always frame_wait_ns.
    bool adaptive_wait = true;
    /// adaptive_wait: the longest wait, and the wait before any frame was
    /// seen [ns]; a value below frame_wait_ns means frame_wait_ns.
    std::int64_t max_frame_wait_ns = 1'000'000'000;
    /// adaptive_wait: wait = wait_margin x the longest recent assembly time. >= 1.
    double wait_margin = 2.0;
    /// A complete frame waits at most this long for the feedback on the
    /// previously emitted frame (0 = never waits) [ns, steady clock].
    std::int64_t feedback_wait_ns = 0;
    /// More frames waiting than this: the oldest is emitted as it is.
    int max_pending_frames = 8;
    /// A camera's input missing from this many emitted frames in a row:
    /// frames stop waiting for it until it sends again (see above). 0 = always wait.
    int silent_after_frames = 3;
    std::string stage = "budget";  ///< Trace stage name
  };

  BudgetNode(Options options, NodeSink sink);

  /// N cameras; a rig with a LiDAR means DepthSets are expected (expect_depth).
  /// A new rig keeps the state of the cameras that remain; waiting frames keep
  /// the inputs of cameras that are still in the rig.
  Status set_rig(const Rig& rig);
  bool ready() const { return manager_.has_value(); }
  int num_cameras() const { return manager_ ? manager_->num_cameras() : 0; }

  std::vector<BudgetOutput> on_features(const msg::FeatureSet& m, TimeNs steady_now_ns);
  std::vector<BudgetOutput> on_depth(const msg::DepthSet& m, TimeNs steady_now_ns);
  /// The same, keeping the message without a copy.
  std::vector<BudgetOutput> on_features(msg::FeatureSet&& m, TimeNs steady_now_ns);
  std::vector<BudgetOutput> on_depth(msg::DepthSet&& m, TimeNs steady_now_ns);
  void on_feedback(const msg::TrackingFeedback& m);
  /// Frames whose wait ran out (or that feedback released).
  std::vector<BudgetOutput> poll(TimeNs steady_now_ns);

  std::size_t waiting() const { return pending_.size(); }
  /// How long a frame waits now for its missing inputs [ns] (see adaptive_wait).
  std::int64_t frame_wait_now_ns() const;
  /// Frames whose assembly times the adaptive wait looks at.
  static constexpr std::size_t kAssemblyWindow = 32;
  /// Every counter so far (the totals of what the sink was given with count()).
  const std::map<std::string, std::uint64_t>& counters() const { return counters_; }
  const BudgetManager* manager() const { return manager_ ? &*manager_ : nullptr; }

 private:
  struct Pending {
    std::vector<std::optional<msg::FeatureSet>> features;  ///< per rig camera
    std::vector<std::optional<msg::DepthSet>> depths;      ///< per rig camera (accepted only)
    std::vector<bool> depth_done;                          ///< DepthSet in (accepted or rejected)
    TimeNs first_ns = 0;                                   ///< steady clock of the first input
    TimeNs last_ns = 0;                                    ///< steady clock of the latest input
    std::optional<TimeNs> complete_ns;                     ///< when it became complete
    bool counted_feedback_wait = false;
  };
  void count(const std::string& name, std::uint64_t n = 1);
  void warn(const std::string& message) { sink_.warn(message); }
  bool expects_depth() const { return options_.expect_depth && has_lidar_; }
  /// The checks every input passes: a rig camera, not older than the last
  /// frame out. False: dropped (counted, warned naming `what`).
  bool admit(std::uint32_t camera_index, TimeNs stamp, std::uint64_t frame_seq, const std::string& what,
             TimeNs steady_now_ns);
  void record_assembly(TimeNs assembly_ns);
  /// Counts and (for each camera the 1st, 2nd, 4th ... time) warns which cameras a frame lacks.
  void report_incomplete(TimeNs exposure_ns, const Pending& p);
  bool complete(const Pending& p) const;
  void check_depth(Pending& p, int camera);
  Pending& frame(TimeNs exposure_ns, TimeNs steady_now_ns);
  void mark(Pending& p, TimeNs steady_now_ns);
  BudgetOutput emit(TimeNs exposure_ns, const Pending& p);

  Options options_;
  NodeSink sink_;
  std::optional<BudgetManager> manager_;
  bool has_lidar_ = false;
  std::map<TimeNs, Pending> pending_;
  std::optional<TimeNs> last_emitted_;
  std::deque<TimeNs> assembly_ns_;                 ///< the last kAssemblyWindow assembly times
  std::map<TimeNs, TimeNs> recent_first_ns_;       ///< exposure -> first input, of the last emitted frames
  std::vector<std::uint64_t> missing_;             ///< per camera: frames emitted without its input
  /// Per camera and input (0 FeatureSet, 1 DepthSet): emitted frames in a
  /// row without it, and whether frames stopped waiting for it.
  std::vector<std::array<int, 2>> missing_in_a_row_;
  std::vector<std::array<bool, 2>> silent_;
  void hear_from(int camera, int input);  ///< an input arrived: not silent any more
  void update_silence(const Pending& p);  ///< after emitting p
  std::optional<TimeNs> latest_feedback_;
  std::map<std::string, std::uint64_t> counters_;
  std::vector<CameraCandidates> frame_;  ///< scratch of emit()
  std::vector<std::vector<int>> source_;
};

}  // namespace omnislam::budget
