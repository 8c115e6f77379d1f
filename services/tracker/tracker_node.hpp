// The tracker service of one camera without the transport: Image in,
// FeatureSet out (docs/tracker.md). main.cpp wires it to DDS; the in-process
// pipeline (services/pipeline) and the tests drive the same class, so
// "in-process == over DDS" compares this class's output with the service's.
//
//   - The tracker is (re)created on every new calibration (set_rig); a rig
//     without this camera is an error and images are then ignored.
//   - The latest quota for this camera (on_quota) applies to the next image;
//     before any quota, tracker.default_quota.
//   - The same image_seq twice in a row (a lockstep resend) is answered once.
//   - A bad image (wrong camera index, undecodable, wrong size) is a warning
//     and an empty FeatureSet with the same trace: downstream stages still
//     see the frame.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>

#include "common/camera/rig.hpp"
#include "common/core/node_sink.hpp"
#include "common/core/result.hpp"
#include "common/msg/messages.hpp"
#include "fusion/tracking/tracker.hpp"
#include "fusion/tracking/tracker_config.hpp"

namespace omnislam::tracker_service {

class TrackerNode {
 public:
  struct Options {
    int camera = 0;                  ///< index into the rig calibration
    tracking::TrackerConfig tracker;
    std::string stage;               ///< Trace stage; "" = service_name(camera)
  };

  TrackerNode(Options options, NodeSink sink);

  /// A (new) calibration: the tracker starts afresh. Fails when the camera
  /// is not in the rig or the tracker cannot be built for its model.
  Status set_rig(const Rig& rig);
  bool ready() const { return tracker_.has_value(); }

  /// The latest BudgetQuota: applies this camera's entry (if any) to the next image.
  void on_quota(const msg::BudgetQuota& m);
  /// The quota the next image will obey.
  std::uint32_t quota() const;

  /// The FeatureSet for one image (trace carried over plus this node's
  /// stage); nullopt when not ready or when the image is a resend.
  std::optional<msg::FeatureSet> on_image(const msg::Image& m);

  /// Stage timings and counts of the last good image (nullopt before one).
  const std::optional<tracking::TrackerFrame>& last_frame() const { return last_frame_; }
  const std::map<std::string, std::uint64_t>& counters() const { return counters_; }

 private:
  void add(const std::string& counter, std::uint64_t n = 1);
  void set(const std::string& counter, std::uint64_t value);

  Options options_;
  NodeSink sink_;
  std::optional<tracking::Tracker> tracker_;
  std::optional<std::uint32_t> quota_;
  std::optional<std::uint64_t> last_image_seq_;
  std::optional<tracking::TrackerFrame> last_frame_;
  std::map<std::string, std::uint64_t> counters_;
  std::uint64_t bad_run_ = 0;  ///< bad images in a row (warned once per kind, see on_image)
  std::string bad_kind_;       ///< the last bad image's message without its numbers
};

}  // namespace omnislam::tracker_service
