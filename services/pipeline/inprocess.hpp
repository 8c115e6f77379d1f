// The whole pipeline in one process, without DDS: the services' node classes
// (TrackerNode per camera, DepthNode, BudgetNode, OptimiserNode) chained in
// the order a lockstep replay delivers their messages over DDS:
//
//   frame k:  images (as the replayer encodes them) -> TrackerNode i
//             scans of frame k                      -> DepthNode
//             FeatureSets                           -> DepthNode -> DepthSets
//             FeatureSets + DepthSets               -> BudgetNode -> BudgetQuota, SelectedFeatures
//             BudgetQuota                           -> every TrackerNode (applies to frame k+1)
//             SelectedFeatures                      -> OptimiserNode -> TrackingFeedback, RigPose, ...
//             TrackingFeedback                      -> BudgetNode (used from frame k+1)
//             RigPose                               -> DepthNode (motion compensation from frame k+1)
//
// This is the reference the services must reproduce exactly in lockstep
// (tests/integration), and the fast way to evaluate the estimator on a
// dataset (tools/inprocess: omnislam-inprocess).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/camera/rig.hpp"
#include "common/core/node_sink.hpp"
#include "common/core/result.hpp"
#include "common/dataset/dropout.hpp"
#include "common/msg/messages.hpp"
#include "fusion/tracking/tracker_config.hpp"
#include "services/budget_manager/budget_node.hpp"
#include "services/depth_registration/depth_node.hpp"
#include "services/pose_optimiser/optimiser_node.hpp"
#include "services/tracker/tracker_node.hpp"

namespace omnislam::pipeline {

/// Every message the nodes pass each other (tests compare them with a
/// recording of the services; empty functions cost nothing).
struct PipelineTaps {
  std::function<void(const msg::FeatureSet&)> features;
  std::function<void(const msg::DepthSet&)> depth;
  std::function<void(const msg::BudgetQuota&)> quota;
  std::function<void(const msg::SelectedFeatures&)> selected;
  std::function<void(const msg::TrackingFeedback&)> feedback;
};

struct PipelineOptions {
  tracking::TrackerConfig tracker;
  depth::DepthNode::Options depth;
  budget::BudgetNode::Options budget;
  optimiser::OptimiserNode::Options optimiser;
  /// false: scans are ignored and no depth stage runs (the budget manager
  /// expects no DepthSets): the no-LiDAR pipeline.
  bool use_lidar = true;
  /// How images reach the trackers: "raw" (decoded, the replayer's default) | "png".
  std::string image_encoding = "raw";
  PipelineTaps taps;
};

/// What one frame produced, plus the cost of each stage.
struct FrameResult {
  std::uint64_t frame_seq = 0;
  TimeNs stamp_ns = 0;
  msg::RigPose pose;
  std::size_t features = 0;      ///< published by the trackers (after their quotas)
  std::size_t with_depth = 0;    ///< of those, with DEPTH_OK
  std::size_t selected = 0;      ///< handed to the optimiser
  double tracker_ms = 0, depth_ms = 0, budget_ms = 0, optimiser_ms = 0;  ///< wall time, summed over cameras
};

class InProcessPipeline {
 public:
  /// Fails on invalid options.
  static Result<std::unique_ptr<InProcessPipeline>> create(PipelineOptions options, NodeSink sink = {});

  /// A (new) calibration: every node starts afresh.
  Status set_rig(const Rig& rig);
  const std::optional<Rig>& rig() const { return rig_; }
  const optimiser::OptimiserNode& optimiser() const { return *optimiser_; }

  /// One rig frame: its images (one per camera, same stamp; as published
  /// by the replayer) and the scans the replayer publishes with it. Fails
  /// only when there is no calibration; a frame whose pose could not be
  /// computed yields nullopt (counted by the nodes).
  Result<std::optional<FrameResult>> process_frame(const std::vector<msg::Image>& images,
                                                   const std::vector<msg::PointCloud>& scans);

 private:
  InProcessPipeline(PipelineOptions options, NodeSink sink);

  PipelineOptions options_;
  NodeSink sink_;
  std::optional<Rig> rig_;
  std::vector<std::unique_ptr<tracker_service::TrackerNode>> trackers_;
  std::unique_ptr<depth::DepthNode> depth_;
  std::unique_ptr<budget::BudgetNode> budget_;
  std::unique_ptr<optimiser::OptimiserNode> optimiser_;
  std::optional<msg::BudgetQuota> quota_;
};

struct RunOptions {
  double start_s = 0.0;  ///< skip data before first stamp + start_s [s] (as the replayer's --start)
  double end_s = 0.0;    ///< stop after first stamp + end_s [s]; 0 = to the end (--end)
  std::size_t max_frames = 0;  ///< 0 = all
  /// Called after every frame (progress, writing poses).
  std::function<void(const FrameResult&)> on_frame;
  /// Dataset warnings (default: logged).
  std::function<void(const std::string&)> on_warning;
  /// Sensor dropouts injected as the data is read (common/dataset/dropout.hpp;
  /// times from the first stamp of the data, before --start applies).
  std::vector<dataset::DropoutSpec> dropouts;
};

struct RunResult {
  Rig rig;
  std::vector<FrameResult> frames;
  std::size_t frames_without_pose = 0;
  std::size_t bad_images = 0;
  /// Stamps of the first and last event of the data (whatever --start/--end
  /// kept): "--start is past the end" is said with them. 0 = no data.
  TimeNs first_stamp_ns = 0, last_stamp_ns = 0;
  /// The extrinsics refinement at the end (ExtrinsicsRefiner::summary());
  /// empty when it is off.
  std::string extrinsics_refinement;
  /// What RunOptions::dropouts withheld or blacked out (of the events read:
  /// with --end or max_frames, the read-ahead may count a few beyond).
  dataset::DropoutCounts dropouts;
};

/// Reads a dataset (EuRoC/KITTI folder or MCAP, dataset::open_dataset) and
/// runs it through the pipeline, frames numbered and grouped exactly as
/// `omnislam-sensor-replayer --lockstep` does.
Result<RunResult> run_dataset(const std::string& input, const PipelineOptions& options, const RunOptions& run = {});

/// Reads tracker:, depth:, budget: and optimiser: sections of one YAML file
/// (missing sections keep defaults).
Result<PipelineOptions> read_pipeline_options(const std::string& yaml_path);

}  // namespace omnislam::pipeline
