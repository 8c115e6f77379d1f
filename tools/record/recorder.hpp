// The recorder: chosen topics (or every omnislam topic of the registry)
// written to MCAP as they arrive, raw CDR (no decode), omgidl schemas.
// With `ack` it publishes a FrameAck (omnislam/replay/ack) for every rig
// frame once it has written an image of that frame from every camera of
// the calibration, so a lockstep replay into the recorder loses nothing.
#pragma once

#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include "common/dataset/contract_mcap.hpp"
#include "common/transport/participant.hpp"
#include "common/transport/typed.hpp"

namespace omnislam::record {

struct RecorderConfig {
  std::string output;               ///< .mcap file
  std::vector<std::string> topics;  ///< empty = every topic of the registry (topic_registry.hpp)
  /// Topics or registry patterns not to record ("omnislam/cam/<i>/image": no images, e.g. on a
  /// host that must not pull pixels across the vehicle network).
  std::vector<std::string> exclude;
  int cameras = 8;                  ///< camera indices 0..cameras-1 for "<i>" topics when recording all
  std::string qos;                  ///< "" = each topic's registry profile; else this profile for data topics
  bool ack = false;                 ///< publish FrameAck for every complete frame
  std::string ack_service = "record";
  std::string ack_topic = "omnislam/replay/ack";
  /// What completes a frame for the FrameAck: "image" (an Image of every
  /// camera), "features" (a FeatureSet of every camera) or "depth" (a
  /// DepthSet of every camera) or "pose" (the frame's RigPose), so a
  /// lockstep replay waits for that stage.
  std::string ack_after = "image";
  mcap::WriterOptions mcap;
  Status validate() const;
};

struct RecorderStats {
  std::uint64_t messages = 0, bytes = 0, acks = 0, write_errors = 0;
  std::map<std::string, std::uint64_t> per_topic;
  std::string first_write_error;  ///< the message of the first failed write ("" = none)
};

class Recorder {
 public:
  static Result<std::unique_ptr<Recorder>> create(transport::Participant& participant, RecorderConfig config);
  ~Recorder();
  /// Stops the readers, writes the summary and closes the file.
  Status close();
  RecorderStats stats() const;
  /// Writes the open chunk to the file now and returns the counts: a kill
  /// after this keeps every message counted (omnislam-record calls it every
  /// 100 ms, before its Health report).
  RecorderStats flush();
  /// Topics being recorded.
  const std::vector<std::string>& topics() const { return topic_names_; }

 private:
  explicit Recorder(RecorderConfig c) : config_(std::move(c)) {}
  void on_sample(const std::string& topic, const std::string& type, transport::RawSample&& s);
  void on_frame_done(std::uint64_t frame_seq, std::int64_t exposure_ns);
  void on_frame_item(std::uint64_t frame, std::int64_t exposure_ns, std::uint32_t camera);

  RecorderConfig config_;
  std::vector<std::string> topic_names_;
  mutable std::mutex mutex_;
  std::unique_ptr<dataset::ContractMcapWriter> writer_;
  std::unique_ptr<transport::Publisher<msg::FrameAck>> ack_pub_;
  std::vector<std::unique_ptr<transport::RawReader>> readers_;
  RecorderStats stats_;
  bool closed_ = false;
  std::size_t num_cameras_ = 0;  // from the calibration (0 = unknown)
  std::map<std::uint64_t, std::set<std::uint32_t>> frames_;  // frame_seq -> cameras written
  std::map<std::uint64_t, std::int64_t> frame_stamp_;
  std::uint64_t acked_up_to_ = 0;
  bool any_acked_ = false;
};

}  // namespace omnislam::record
