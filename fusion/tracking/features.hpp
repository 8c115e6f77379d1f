// What the tracker hands out per frame: plain value types, no OpenCV, so
// services and other rooms can include this freely.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "common/core/time.hpp"

namespace omnislam::tracking {

/// Feature ids: upper 8 bits the camera index, lower 56 bits a per-camera
/// counter (idl/omnislam/features.idl, Feature.id).
inline constexpr int kCameraIdShift = 56;
inline std::uint64_t make_feature_id(int camera_index, std::uint64_t counter) {
  return (static_cast<std::uint64_t>(camera_index & 0xff) << kCameraIdShift) |
         (counter & ((std::uint64_t{1} << kCameraIdShift) - 1));
}
inline int camera_of_feature(std::uint64_t id) { return static_cast<int>(id >> kCameraIdShift); }

using OrbDescriptor = std::array<std::uint8_t, 32>;

struct Feature {
  std::uint64_t id = 0;      ///< unique in the rig, stable while tracked
  float u = 0, v = 0;        ///< pixel [px], OpenCV convention (0,0) = centre of the top-left pixel
  Eigen::Vector3f bearing_cam = Eigen::Vector3f::Zero();  ///< unit vector in the camera frame
  std::uint32_t age = 0;     ///< frames tracked (0 = detected in this frame)
  float score = 0;           ///< FAST response at detection, larger is better
  bool has_descriptor = false;
  OrbDescriptor descriptor{};  ///< ORB (rBRIEF, 256 bits), valid when has_descriptor
  std::uint32_t descriptor_age = 0;  ///< frames since the descriptor was computed
  float flow_u = 0, flow_v = 0;  ///< displacement over the last frame [px] (0 when new): the tracker's flow prior
};

/// What StageTimings measure: wall-clock time (default), or the CPU time of
/// the calling thread (benchmarks on a shared machine, with OpenCV on one
/// thread: preemption by other processes is not counted).
enum class TimingClock { Wall, ThreadCpu };

/// Cost of one frame per stage [ms] (see TimingClock).
struct StageTimings {
  double pyramid_ms = 0;  ///< grey pyramid (+ Scharr derivatives for KLT), gain estimate and compensation
  double klt_ms = 0;      ///< forward and backward pyramidal Lucas-Kanade
  double anchor_ms = 0;   ///< anchored refinement of the tracks and new anchors (TrackerConfig::anchor_refinement)
  double ransac_ms = 0;   ///< bearings of the tracks + essential-matrix RANSAC
  double detect_ms = 0;   ///< FAST in cells that need features + bearings of new corners
  double orb_ms = 0;      ///< ORB descriptors of new (or refreshed) features
  double select_ms = 0;   ///< quota selection
  double total_ms = 0;
};

struct TrackerCounts {
  int tracked_in = 0;       ///< live features from the previous frame
  int lost_klt = 0;         ///< KLT failed or the track left the valid area
  int lost_fb = 0;          ///< forward-backward check failed
  int lost_ransac = 0;      ///< rejected by the bearing RANSAC
  int anchored = 0;         ///< tracks refined against their anchor patch (anchor_refinement)
  int reanchored = 0;       ///< tracks whose alignment failed: KLT's position kept, patch sampled again
  int unaligned = 0;        ///< alignment failed, KLT's position kept, the anchor too (anchor_patience_frames)
  int lost_crowded = 0;     ///< dropped: too close to an older track, or cell over-full
  int tracked = 0;          ///< tracks that survived into this frame
  int detected = 0;         ///< new corners added in this frame
};

/// Brightness change estimated between the previous and this image
/// (TrackerConfig::gain_compensation): this = gain x previous.
struct PhotometricChange {
  double gain = 1.0;
  double bias = 0.0;         ///< [grey levels]; 0 (the model is a gain: exposure / sensor gain)
  bool fitted = false;       ///< an estimate was possible (enough unsaturated boxes)
  bool compensated = false;  ///< KLT tracked from the previous image times the gain
};

/// Result of Tracker::process for one image.
struct TrackerFrame {
  TimeNs stamp_ns = 0;
  int camera_index = 0;
  int width = 0, height = 0;
  std::uint32_t quota = 0;           ///< the quota applied
  std::uint32_t num_candidates = 0;  ///< live features before the quota
  std::vector<Feature> features;     ///< published features (at most `quota`), by id
  TrackerCounts counts;
  StageTimings timings;
  PhotometricChange photometric;
};

}  // namespace omnislam::tracking
