// Latency and throughput of a recorded run from the Trace stamps of its
// messages (docs/bench-pipeline.md). Reads an MCAP written by
// omnislam-record: RigPose (omnislam/rig/pose), and when recorded the
// FeatureSets, DepthSets and Images of each camera, and joins them by
// trace.frame_seq. Every stamp is a stage's wall clock [ns]; nothing here
// uses the log time (receive time) of the recording.
//
// Per frame (k = trace.frame_seq):
//   source_ns    the "replayer" stage of the RigPose's trace (the publish of
//                the image whose FeatureSet the budget manager took first)
//   tracked_ns   the latest tracker stamp (last stage of each camera's FeatureSet)
//   depth_ns     the latest "depth" stamp of the frame's DepthSets
//   budget_ns    the "budget" stage of the RigPose's trace
//   pose_ns      the "optimiser" stage of the RigPose's trace
// end_to_end = pose - source; the stages are the differences of successive
// completion times (tracker = tracked - source, depth = depth - tracked,
// budget = budget - depth (tracked without depth), optimiser = pose - budget),
// so for a frame with every part they sum to end_to_end exactly.
// Per camera: tracker = its FeatureSet's tracker stamp - its own replayer
// stamp; depth = its DepthSet's depth stamp - its FeatureSet's tracker stamp.
// publish_spread = last - first replayer stamp of a frame's FeatureSets.
// between_frames = source of frame k+1 - pose of frame k (consecutive
// frame_seq; in lockstep this is the acknowledgement round trip plus the
// replayer's read and decode of the next frame).
// sustained_hz = (poses - 1) / (last pose_ns - first pose_ns); publish_hz =
// (last - first frame_seq) / (their earliest replayer stamps' difference).
// Percentiles are nearest-rank: the value at sorted index ceil(p/100 * n) - 1.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/core/result.hpp"

namespace omnislam::trace_stats {

struct Stats {
  std::size_t n = 0;
  std::int64_t p50_ns = 0, p90_ns = 0, p99_ns = 0, max_ns = 0, min_ns = 0, mean_ns = 0;
};
/// Nearest-rank percentiles of `v` (n = 0: all zero). mean rounded toward zero.
Stats stats_of(std::vector<std::int64_t> v);
/// Nearest-rank percentile p in (0, 100] of a sorted, non-empty vector.
std::int64_t percentile(const std::vector<std::int64_t>& sorted, double p);

struct CameraStats {
  int camera = 0;
  std::size_t feature_sets = 0, depth_sets = 0;
  Stats tracker, depth;
};

/// One frame's figures (the same definitions as the statistics; a missing
/// part is nullopt).
struct FrameRow {
  std::uint64_t frame_seq = 0;
  std::optional<std::int64_t> end_to_end_ns, tracker_ns, depth_ns, budget_ns, optimiser_ns, spread_ns;
  int slowest_camera = -1;  ///< the camera whose FeatureSet came last (-1: none recorded)
  /// Per camera: its FeatureSet's tracker stamp - its own image's replayer
  /// stamp (as CameraStats::tracker), and that replayer stamp - the frame's
  /// first one (when the replayer published its image).
  std::map<int, std::int64_t> camera_tracker_ns, camera_published_after_ns;
};

struct Report {
  std::string recording;
  std::uint64_t frames_published = 0;
  std::string frames_published_from;  ///< "option", "images", "features" or "poses"
  std::size_t poses = 0;              ///< distinct frame_seq with a RigPose
  std::size_t duplicate_poses = 0;    ///< further RigPoses of a frame_seq already seen (the first is used)
  std::map<std::string, std::size_t> poses_by_state;
  std::vector<std::uint64_t> missing_frames;  ///< frame_seq in [0, frames_published) without a pose
  double sustained_hz = 0;
  double pose_span_s = 0;             ///< last - first pose_ns [s]
  /// (last - first frame_seq) / (their publish stamps' difference), a
  /// frame's publish stamp being the earliest replayer stamp of its RigPose
  /// and FeatureSets (frames that left no trace in between still count):
  /// the rate the source achieved (live: below the capture rate when the
  /// replayer cannot keep up).
  double publish_hz = 0;
  double publish_span_s = 0;
  Stats end_to_end;
  std::vector<std::pair<std::string, Stats>> stages;  ///< tracker, depth (with DepthSets), budget, optimiser
  std::vector<CameraStats> cameras;
  Stats publish_spread, between_frames;
  std::vector<std::string> notes;     ///< what could not be measured and why
  std::uint64_t warmup = 0;           ///< Options::warmup
  std::vector<FrameRow> frames;       ///< every posed frame, warm-up included, by frame_seq
};

struct Options {
  std::optional<std::uint64_t> frames_published;  ///< else from the recording
  std::string pose_topic = "omnislam/rig/pose";
  /// Latency figures leave out frames with frame_seq < warmup (start-up:
  /// first images, lazy allocations); counts and the sustained rate keep them.
  std::uint64_t warmup = 0;
};

/// Errors: unreadable file, no RigPose, a sample that does not decode.
Result<Report> analyse(const std::string& mcap_path, const Options& options = {});

std::string to_table(const Report& r);
/// One line per posed frame (frame_seq, end to end, the stages, publish
/// spread, slowest camera) [ms]: where a high percentile comes from.
std::string frames_table(const Report& r);
nlohmann::json to_json(const Report& r);

}  // namespace omnislam::trace_stats
