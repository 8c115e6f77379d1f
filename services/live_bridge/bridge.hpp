// The live bridge (docs/live-view.md): DDS readers of the pipeline's topics
// -> the channels of a LiveServer (ws_server.hpp); main.cpp is the service
// shell (options, participant, run loop).
//   in:  the omnislam topics given by BridgeOptions::topics (default: every
//        topic but the images and LiDAR scans), plus what the converted
//        channels need: omnislam/rig/calibration, omnislam/rig/pose,
//        omnislam/map/points, omnislam/budget/selected, omnislam/health;
//        omnislam/cam/<i>/image (best effort) only while a client subscribes
//        to live/cam/<i>/image
//   out: (WebSocket) every bridged topic under its own name, encoding "cdr",
//        schema = the contract's OMG IDL ("omgidl"); and, JSON-encoded with
//        Foxglove's schemas: live/pose, live/trajectory, live/tf,
//        live/tf/cameras, live/scene, live/map, live/cam/<i>/image,
//        live/cam/<i>/features, with a reference trajectory live/ground_truth;
//        for the page: live/health, live/stats.
//        (DDS) through the HealthReporter given: counters decode_errors,
//        bad_images, thumbnails, clients, clients_total, messages_sent,
//        messages_dropped, messages_throttled, bad_client_requests, http_requests
// A slow client never slows the pipeline: DDS callbacks only copy into the
// server's per-client bounded queues (ws_server.hpp).
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "common/core/result.hpp"
#include "common/core/time.hpp"
#include "common/msg/messages.hpp"
#include "common/transport/health.hpp"
#include "common/transport/participant.hpp"
#include "services/live_bridge/live_converter.hpp"
#include "services/live_bridge/ws_server.hpp"

namespace omnislam::live {

/// What the bridge offers; each is a command-line option of
/// omnislam-live-bridge (main.cpp, where they are documented for users).
struct BridgeOptions {
  std::vector<std::string> topics;    ///< --topics: bridged as CDR (patterns with <i>); empty = defaults
  std::uint32_t thumbnail_width = 320;  ///< --thumbnail-width: thumbnails at most this wide [px]
  double thumbnail_hz = 5;            ///< --thumbnail-hz: per camera [Hz]; 0 = no thumbnails
  double aggregate_hz = 2;            ///< --aggregate-hz: live/trajectory and live/map [Hz]
  std::string world_frame = "world";  ///< --world-frame: frame id of poses, trajectory and map
  std::string rig_frame = "rig";      ///< --rig-frame: frame id of the rig (child of live/tf)
};

/// `pattern` with its "<i>" replaced by `i` (unchanged without "<i>").
std::string camera_topic(const std::string& pattern, int i);

/// The bridge: DDS readers -> server channels.
class Bridge {
 public:
  Bridge(transport::Participant& part, LiveServer& server, transport::HealthReporter& health, BridgeOptions o)
      : part_(part), server_(server), health_(health), o_(std::move(o)),
        converter_({o_.thumbnail_width, o_.world_frame, o_.rig_frame}) {}

  /// A reference trajectory for live/ground_truth (LiveConverter::set_ground_truth); before start().
  void set_ground_truth(eval::Trajectory reference) { converter_.set_ground_truth(std::move(reference)); }

  /// Adds the converted channels and the readers of the fixed topics; fails
  /// for a --topics entry that is not an omnislam topic or a QoS profile
  /// that is missing.
  Status start();

  /// Main-loop work: per-camera readers once the calibration tells the
  /// cameras, thumbnails, the aggregates, stats. Never called from DDS threads.
  void tick();

 private:
  void add_json(const LiveChannel& c);
  void publish(std::uint64_t log_time, const std::vector<LiveMessage>& messages);
  bool wanted_as_cdr(const std::string& topic) const;
  Status ensure_reader(const std::string& topic);

  // ---- DDS threads: short work only ----
  void on_sample(const std::string& topic, const std::string& type, std::uint32_t channel, transport::RawSample&& s);
  void convert(const std::string& topic, const std::string& type, const transport::RawSample& s,
               std::uint64_t log_time);
  void on_pose(const msg::RigPose& p, std::uint64_t log_time);
  void on_image(const std::string& topic, transport::RawSample&& s);
  void on_calibration_sample(const msg::RigCalibration& cal, std::uint64_t log_time);
  void decode_error(const std::string& m);

  // ---- main loop ----
  void on_calibration(const msg::RigCalibration& cal);
  /// Images are large: a camera's image topic is read for thumbnails only
  /// while a client subscribes to its live/cam/<i>/image (unless --topics
  /// bridges the images as CDR, which reads them all the time).
  void follow_thumbnail_subscriptions();
  void encode_thumbnails();
  void publish_aggregates();
  void publish_stats(TimeNs period_ns);

  struct Camera {
    std::string name;
    std::uint32_t image_channel = 0;
    TimeNs last_thumbnail_ns = 0;
    std::vector<std::uint8_t> pending;
  };

  transport::Participant& part_;
  LiveServer& server_;
  transport::HealthReporter& health_;
  BridgeOptions o_;
  std::uint32_t ch_stats_ = 0;
  TimeNs last_aggregate_ns_ = 0, last_stats_ns_ = steady_now_ns();

  std::mutex mutex_;  // everything below
  LiveConverter converter_;
  std::map<std::string, std::uint32_t> channels_;  // converted topic -> server channel
  std::vector<Camera> cameras_;
  std::optional<msg::RigCalibration> new_calibration_;
  std::map<std::string, std::uint64_t> counts_, counts_prev_;
  std::uint64_t poses_ = 0;
  std::string last_state_ = "-";
  double last_latency_ms_ = 0, latency_sum_ms_ = 0;
  std::uint64_t latency_n_ = 0;
  std::vector<std::pair<std::string, double>> last_stages_;

  std::map<std::string, std::unique_ptr<transport::RawReader>> thumbnail_readers_;  // main loop only
  std::map<std::string, std::unique_ptr<transport::RawReader>> readers_;  // last: callbacks stop first
};

}  // namespace omnislam::live
