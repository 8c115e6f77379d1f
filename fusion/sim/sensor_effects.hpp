// Real-sensor effects of the simulator (all off by default, so a sequence
// without them renders the same bytes as before):
//   - per-camera auto-exposure steps: a camera's brightness gain jumps to a
//     new value in [min_gain, max_gain] at seeded random times;
//   - calibration error: the calibration the pipeline reads (rig.yaml) is the
//     true rig perturbed per sensor by a seeded rotation of exactly the given
//     angle and a translation of exactly the given length, while rendering
//     and the LiDAR use the truth.
// (The LiDAR's own rate, sweep phase and clock offset are in SequenceOptions.)
// Everything is a pure function of (options, seed, sensor index).
//
//   sim::ExposureStepOptions e; e.mean_interval_s = 2.0;
//   auto steps = sim::make_exposure_steps(e, seed, camera, start_ns, end_ns);
//   double gain = sim::exposure_gain_at(steps, t_ns);   // 1 before the first step
//   Rig calib = sim::perturb_calibration(true_rig, sim::CalibrationError{...}, seed);
#pragma once

#include <cstdint>
#include <vector>

#include "common/camera/rig.hpp"
#include "common/core/result.hpp"
#include "common/core/time.hpp"

namespace omnislam::sim {

struct ExposureStepOptions {
  /// Mean time between two gain steps of one camera [s] (exponentially
  /// distributed intervals, independent per camera); 0 = no steps (gain 1).
  double mean_interval_s = 0.0;
  /// Range of the gain after a step (uniform); the gain is 1 before a
  /// camera's first step. Multiplies RenderOptions::exposure.
  double min_gain = 0.6;
  double max_gain = 1.4;
  /// Smallest |new gain - old gain| of a step (a step is visible).
  double min_change = 0.1;

  bool enabled() const { return mean_interval_s > 0.0; }
  /// Names the bad key ("exposure_steps.min_gain: ...").
  Status validate() const;
};

/// One step: from stamp_ns on, the camera's gain is `gain`.
struct ExposureStep {
  TimeNs stamp_ns = 0;
  double gain = 1.0;
};

/// The steps of camera `camera` in (start_ns, end_ns], in time order.
std::vector<ExposureStep> make_exposure_steps(const ExposureStepOptions& options, std::uint64_t seed,
                                              int camera, TimeNs start_ns, TimeNs end_ns);
/// The gain at t_ns (1 before the first step).
double exposure_gain_at(const std::vector<ExposureStep>& steps, TimeNs t_ns);

struct CalibrationError {
  /// Per camera: rotation angle [deg] and translation length [m] of the
  /// error of T_rig_cam in the written calibration (random axis/direction).
  double camera_rotation_deg = 0.0;
  double camera_translation_m = 0.0;
  /// The same for T_rig_lidar.
  double lidar_rotation_deg = 0.0;
  double lidar_translation_m = 0.0;

  bool enabled() const {
    return camera_rotation_deg != 0.0 || camera_translation_m != 0.0 || lidar_rotation_deg != 0.0 ||
           lidar_translation_m != 0.0;
  }
  /// Names the bad key ("calibration_error.camera_rotation_deg: ...").
  Status validate() const;
};

/// The rig as its (wrong) calibration says: T_rig_sensor' = T_rig_sensor * dT
/// with dT a rotation of exactly the stated angle about a random axis and a
/// translation of exactly the stated length in a random direction (both in
/// the sensor frame), seeded per sensor. Intrinsics are unchanged.
Rig perturb_calibration(const Rig& truth, const CalibrationError& error, std::uint64_t seed);

}  // namespace omnislam::sim
