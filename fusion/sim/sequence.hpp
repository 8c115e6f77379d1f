// A whole simulated sequence in memory: rig + trajectory + world, frame k
// (all camera images at one rig exposure stamp) and LiDAR scan k on demand.
// Deterministic: the same options (seed) give identical bytes for any
// thread count; frames can be generated in any order.
//
//   sim::SequenceOptions o;
//   o.rig = *sim::make_preset("stereo_pinhole", 0.5);
//   o.duration_s = 5;
//   auto seq = sim::Sequence::create(o);                // Result<Sequence>
//   sim::Frame f = seq->frame(3, /*with_range=*/true);  // images + GT
//   sim::LidarScan s = seq->scan(3);
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "common/core/result.hpp"
#include "common/core/time.hpp"
#include "fusion/sim/image.hpp"
#include "fusion/sim/lidar.hpp"
#include "fusion/sim/presets.hpp"
#include "fusion/sim/render.hpp"
#include "fusion/sim/trajectory.hpp"
#include "fusion/sim/world.hpp"

namespace omnislam::sim {

struct SequenceOptions {
  SimRig rig;                          ///< cameras, LiDAR pose and model
  std::string trajectory = "loop";     ///< loop, straight, figure-eight
  double path_length_m = 300.0;        ///< loop / figure-eight length (straight: enough for the duration)
  double speed_mps = 7.0;              ///< mean speed
  TrajectoryOptions trajectory_options;  ///< start stamp, height, wobble
  double duration_s = 30.0;            ///< sequence length
  double camera_rate_hz = 10.0;        ///< rig exposures per second
  double lidar_rate_hz = 10.0;         ///< sweeps per second (also the LiDAR's spin rate)
  TimeNs lidar_offset_ns = 0;          ///< sweep k starts at stamp(k) + offset (LiDAR rate = camera rate)
  std::uint64_t seed = 1;              ///< world, noise, LiDAR
  WorldOptions world;                  ///< seed and road are filled in from the above
  RenderOptions render;                ///< noise, vignetting, threads (seed/camera/frame filled in)

  /// Names the bad key ("sequence.duration_s: must be > 0, got -1").
  Status validate() const;
};

struct Frame {
  std::int64_t index = 0;
  TimeNs stamp_ns = 0;                       ///< exposure time of every camera
  Eigen::Isometry3d T_world_rig = Eigen::Isometry3d::Identity();
  std::vector<Eigen::Isometry3d> T_world_cam;  ///< per camera
  std::vector<GrayImage> images;               ///< per camera
  std::vector<FloatImage> ranges;              ///< per camera when asked, else empty
};

class Sequence {
 public:
  static Result<Sequence> create(const SequenceOptions& options);

  const SequenceOptions& options() const { return options_; }
  const SimRig& rig() const { return options_.rig; }
  const World& world() const { return world_; }
  const Trajectory& trajectory() const { return trajectory_; }
  const CameraRays& rays(int camera) const { return rays_[camera]; }

  std::int64_t frame_count() const { return frame_count_; }
  TimeNs frame_stamp_ns(std::int64_t k) const;
  /// Renders frame k (0 <= k < frame_count()).
  Frame frame(std::int64_t k, bool with_range = false) const;

  /// 0 without a LiDAR in the rig.
  std::int64_t scan_count() const { return scan_count_; }
  TimeNs scan_stamp_ns(std::int64_t k) const;
  LidarScan scan(std::int64_t k) const;

 private:
  SequenceOptions options_;
  Trajectory trajectory_;
  World world_;
  std::vector<CameraRays> rays_;
  std::int64_t frame_count_ = 0, scan_count_ = 0;
};

}  // namespace omnislam::sim
