// The sensor replayer: a dataset (EuRoC/KITTI folder, MCAP file) published
// on the omnislam topics, in real time x speed or in lockstep.
//
// Publishes RigCalibration on omnislam/rig/calibration ("calibration" QoS:
// reliable, transient local, so late joiners get it), then the images
// (omnislam/cam/<i>/image, Image) and scans (omnislam/lidar/scan,
// PointCloud, per-point time_offset_ns) in stamp order. Every message has
// trace.exposure_ns = the sensor stamp and trace.frame_seq = the rig frame
// (images with the same stamp are one frame) plus a "replayer" trace stage.
//
// Lockstep: frame k+1 is published only after frame k was acknowledged by
// `ack_count` services (FrameAck on omnislam/replay/ack, or RigPose on
// omnislam/rig/pose whose trace.frame_seq is k); a timeout is a warning, a
// Health counter (ack_timeouts), and the replay goes on. Scans are published
// as their stamp comes, without waiting.
//
// Read-ahead: events are read and images decoded (image_encoding "raw") by
// a dataset::PrefetchReader ahead of their publish time, in decode_threads
// threads, so decoding is not on the path from "exposure" to pose and frame
// k+1 is decoded while the pipeline works on frame k.
//
// Live admission (real time, max_in_flight > 0): the replayer follows the
// RigPose stream; when more than max_in_flight frames are published and not
// yet posed, the next frame is skipped whole at the input (all its images;
// scans still go out), counted in frames_skipped with a Health warning, so a
// machine that cannot keep up drops whole frames here instead of half frames
// downstream. Without any pose for admission_timeout_s (no optimiser yet, or
// it died) frames are not held back.
#pragma once

#include <atomic>
#include <condition_variable>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>

#include "common/dataset/dataset.hpp"
#include "common/dataset/dropout.hpp"
#include "common/dataset/prefetch.hpp"
#include "common/transport/health.hpp"
#include "common/transport/typed.hpp"

namespace omnislam::replay {

struct ReplayerConfig {
  std::string input;                ///< dataset folder or MCAP file
  std::vector<dataset::DropoutSpec> dropouts;  ///< sensor dropouts injected as the data is read (common/dataset/dropout.hpp)
  double speed = 1.0;               ///< real-time factor (> 0); ignored in lockstep
  bool lockstep = false;
  int ack_count = 1;                ///< lockstep: services that must acknowledge each frame (>= 1)
  std::string ack_source = "ack";   ///< "ack" (FrameAck on ack_topic) | "pose" (RigPose frame_seq)
  std::string ack_topic = "omnislam/replay/ack";
  double ack_timeout_s = 10.0;      ///< lockstep: give up on a frame after this [s]
  std::string image_encoding = "raw";  ///< "raw" (decode PNG/JPEG to mono8/rgb8) | "png" (file bytes)
  double start_s = 0.0;             ///< skip data before first stamp + start_s [s]
  double end_s = 0.0;               ///< stop after first stamp + end_s [s]; 0 = to the end
  bool loop = false;                ///< start again at the end (stamps shifted, frame_seq goes on)
  std::string sensor_qos;           ///< QoS profile of images/scans; "" = "stream" in lockstep, else "sensor"
  int wait_readers = -1;            ///< readers per image topic to wait for before the first frame; -1 = 1 in lockstep, 0 otherwise
  double wait_timeout_s = 30.0;     ///< [s]
  double progress_period_s = 1.0;   ///< progress line on stderr every ... [s]; 0 = none
  int read_ahead = 16;              ///< events read (and decoded) ahead of publishing, >= 1
  int decode_threads = 2;           ///< threads decoding images ahead, >= 1
  /// Live: frames published but not yet posed (RigPose) above which the next
  /// frame is skipped whole at the input; 0 = never skip. Ignored in lockstep.
  int max_in_flight = 0;
  /// Live admission: poses older than this do not hold frames back [s], > 0.
  double admission_timeout_s = 2.0;
  /// After the readers matched (lockstep or wait_readers > 0), this long
  /// before the first frame, for the readers' side of the match [s], in [0, 10].
  double match_settle_s = 0.2;
  /// Names the first bad key.
  Status validate() const;
};

struct ReplayerStats {
  std::uint64_t frames = 0, images = 0, scans = 0, calibrations = 0;
  std::uint64_t ack_timeouts = 0, bad_images = 0, loops = 0;
  std::uint64_t frames_skipped = 0;  ///< live admission: whole frames not published
};

class Replayer {
 public:
  static Result<std::unique_ptr<Replayer>> create(transport::Participant& participant,
                                                  ReplayerConfig config,
                                                  transport::HealthReporter* health = nullptr);
  ~Replayer();
  /// Replays until the end (or forever with loop) or transport::stop_requested().
  Status run();
  void set_paused(bool paused);
  void toggle_pause() { set_paused(!paused_.load()); }
  bool paused() const { return paused_.load(); }
  ReplayerStats stats() const;

 private:
  Replayer(transport::Participant& p, ReplayerConfig c, transport::HealthReporter* h);
  Status setup(const dataset::CalibrationEvent& cal);
  Status publish_image(dataset::ImageEvent& im, const Status& decoded, std::uint64_t frame);
  /// Live admission: false when frame `frame` is to be skipped whole.
  bool admit_frame(std::uint64_t frame);
  Status publish_scan(const dataset::ScanEvent& sc, std::uint64_t frame);
  bool wait_ack(std::uint64_t frame, TimeNs exposure_ns);
  bool pace(TimeNs stamp_ns);  // real time; false when stopped
  void progress(bool force);
  void on_ack(const std::string& service, std::uint64_t frame);

  transport::Participant& participant_;
  ReplayerConfig config_;
  transport::HealthReporter* health_;
  std::unique_ptr<dataset::PrefetchReader> input_;
  std::unique_ptr<transport::Publisher<msg::RigCalibration>> calibration_pub_;
  std::map<int, std::unique_ptr<transport::Publisher<msg::Image>>> image_pubs_;
  std::unique_ptr<transport::Publisher<msg::PointCloud>> scan_pub_;
  std::unique_ptr<transport::Subscriber<msg::FrameAck>> ack_sub_;
  std::unique_ptr<transport::Subscriber<msg::RigPose>> pose_sub_;
  std::vector<std::string> camera_names_;
  std::map<int, std::uint64_t> image_seq_;
  std::uint64_t scan_seq_ = 0;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::map<std::string, std::uint64_t> acked_;  // service -> highest frame acknowledged
  // Live admission: when the newest pose (acked_["pose"]) came (steady clock).
  TimeNs posed_steady_ns_ = 0;
  std::deque<std::uint64_t> in_flight_;  // frames published (oldest first), up to the newest posed
  std::atomic<bool> paused_{false};
  ReplayerStats stats_;
  // Real-time pacing.
  bool clock_started_ = false;
  TimeNs wall_start_ = 0, data_start_ = 0;
  TimeNs last_progress_ = 0, progress_start_ = 0;
  TimeNs current_stamp_ = 0;
};

}  // namespace omnislam::replay
