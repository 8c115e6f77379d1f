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
#include "fusion/sim/sensor_effects.hpp"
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
  double lidar_rate_hz = 10.0;         ///< sweeps per second (also the LiDAR's spin rate), independent of the camera rate
  /// Phase of the sweeps: sweep k starts (truly) at start + offset + k / lidar_rate_hz,
  /// frame k is exposed at start + k / camera_rate_hz.
  TimeNs lidar_offset_ns = 0;
  /// Clock error of the LiDAR: the stamps it reports (LidarScan::stamp_ns,
  /// the dataset's lidar0 stamps) are its true sweep starts + this [ns];
  /// the points are still measured at their true times. 0 = same clock.
  TimeNs lidar_clock_offset_ns = 0;
  ExposureStepOptions exposure_steps;  ///< per-camera auto-exposure steps (off by default)
  CalibrationError calibration_error;  ///< error of the written calibration (off by default)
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
  std::vector<double> exposure_gain;           ///< per camera: auto-exposure gain (1 without steps)
};

class Sequence {
 public:
  static Result<Sequence> create(const SequenceOptions& options);

  const SequenceOptions& options() const { return options_; }
  /// The true rig (rendering and the LiDAR use it).
  const SimRig& rig() const { return options_.rig; }
  /// The rig as its calibration says (= rig().rig without calibration_error).
  const Rig& calibration_rig() const { return calibration_rig_; }
  /// Auto-exposure steps of camera i (empty without exposure_steps).
  const std::vector<ExposureStep>& exposure_steps(int camera) const { return exposure_steps_[camera]; }
  const World& world() const { return world_; }
  const Trajectory& trajectory() const { return trajectory_; }
  const CameraRays& rays(int camera) const { return rays_[camera]; }

  std::int64_t frame_count() const { return frame_count_; }
  TimeNs frame_stamp_ns(std::int64_t k) const;
  /// Renders frame k (0 <= k < frame_count()).
  Frame frame(std::int64_t k, bool with_range = false) const;

  /// 0 without a LiDAR in the rig.
  std::int64_t scan_count() const { return scan_count_; }
  /// The stamp the LiDAR reports for sweep k (true start + lidar_clock_offset_ns).
  TimeNs scan_stamp_ns(std::int64_t k) const;
  /// When sweep k truly starts (its first column fires).
  TimeNs scan_true_start_ns(std::int64_t k) const;
  LidarScan scan(std::int64_t k) const;
  /// The same sweep without range noise: the same points (same dropouts, same
  /// order) at their exact ranges — ground truth for scan(k). (A point whose
  /// noisy range fell outside [min, max range] may be present here only.)
  LidarScan exact_scan(std::int64_t k) const;

 private:
  SequenceOptions options_;
  Trajectory trajectory_;
  World world_;
  std::vector<CameraRays> rays_;
  Rig calibration_rig_;
  std::vector<std::vector<ExposureStep>> exposure_steps_;
  std::int64_t frame_count_ = 0, scan_count_ = 0;
};

}  // namespace omnislam::sim
