#include "fusion/sim/sensor_effects.hpp"

#include <cmath>

#include <fmt/format.h>

#include "fusion/sim/procedural.hpp"

namespace omnislam::sim {
namespace {

constexpr std::uint64_t kExposureTag = 0x6578706f73757265ULL;  // "exposure"
constexpr std::uint64_t kCalibTag = 0x63616c6962ULL;           // "calib"

// A unit vector from two uniforms (uniform on the sphere).
Eigen::Vector3d unit_vector(std::uint64_t h) {
  const double z = 2.0 * to_unit(hash_combine(h, 1)) - 1.0;
  const double phi = 2.0 * M_PI * to_unit(hash_combine(h, 2));
  const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
  return {r * std::cos(phi), r * std::sin(phi), z};
}

Eigen::Isometry3d error_pose(std::uint64_t h, double angle_deg, double length_m) {
  Eigen::Isometry3d dT = Eigen::Isometry3d::Identity();
  dT.linear() = Eigen::AngleAxisd(angle_deg * M_PI / 180.0, unit_vector(hash_combine(h, 10))).toRotationMatrix();
  dT.translation() = length_m * unit_vector(hash_combine(h, 20));
  return dT;
}

}  // namespace

Status ExposureStepOptions::validate() const {
  if (!(mean_interval_s >= 0.0 && mean_interval_s <= 3600.0)) {
    return fail(fmt::format("exposure_steps.mean_interval_s: must be in [0, 3600] s (0 = off), got {}",
                            mean_interval_s));
  }
  if (!(min_gain > 0.0 && min_gain <= 1.0)) {
    return fail(fmt::format("exposure_steps.min_gain: must be in (0, 1], got {}", min_gain));
  }
  if (!(max_gain >= 1.0 && max_gain <= 4.0)) {
    return fail(fmt::format("exposure_steps.max_gain: must be in [1, 4], got {}", max_gain));
  }
  if (!(min_change >= 0.0 && min_change <= 0.5 * (max_gain - min_gain))) {
    return fail(fmt::format("exposure_steps.min_change: must be in [0, (max_gain - min_gain) / 2 = {}], got {}",
                            0.5 * (max_gain - min_gain), min_change));
  }
  return ok_status();
}

std::vector<ExposureStep> make_exposure_steps(const ExposureStepOptions& o, std::uint64_t seed, int camera,
                                              TimeNs start_ns, TimeNs end_ns) {
  std::vector<ExposureStep> steps;
  if (!o.enabled()) return steps;
  const std::uint64_t key = hash_keys(seed, kExposureTag, static_cast<std::uint64_t>(camera));
  double gain = 1.0;
  TimeNs t = start_ns;
  for (std::uint64_t j = 0;; ++j) {
    const std::uint64_t h = hash_combine(key, j);
    const double u = to_unit(hash_combine(h, 1));
    t += static_cast<TimeNs>(std::llround(-o.mean_interval_s * std::log1p(-u) * 1e9)) + 1;
    if (t > end_ns) break;
    double g = gain;
    // Redraw until the step is visible (min_change <= half the range: a
    // value that far away exists on at least one side of any gain).
    for (std::uint64_t r = 0; r < 64 && std::fabs(g - gain) < o.min_change; ++r) {
      g = o.min_gain + (o.max_gain - o.min_gain) * to_unit(hash_combine(h, 100 + r));
    }
    if (std::fabs(g - gain) < o.min_change) g = gain - o.min_gain > o.max_gain - gain ? o.min_gain : o.max_gain;
    gain = g;
    steps.push_back({t, gain});
  }
  return steps;
}

double exposure_gain_at(const std::vector<ExposureStep>& steps, TimeNs t_ns) {
  double gain = 1.0;
  for (const auto& s : steps) {
    if (s.stamp_ns > t_ns) break;
    gain = s.gain;
  }
  return gain;
}

Status CalibrationError::validate() const {
  auto check = [](const char* key, double v, double max, const char* unit) -> Status {
    if (!(v >= 0.0 && v <= max)) {
      return fail(fmt::format("calibration_error.{}: must be in [0, {}] {}, got {}", key, max, unit, v));
    }
    return ok_status();
  };
  if (auto s = check("camera_rotation_deg", camera_rotation_deg, 10.0, "deg"); !s) return s;
  if (auto s = check("camera_translation_m", camera_translation_m, 1.0, "m"); !s) return s;
  if (auto s = check("lidar_rotation_deg", lidar_rotation_deg, 10.0, "deg"); !s) return s;
  if (auto s = check("lidar_translation_m", lidar_translation_m, 1.0, "m"); !s) return s;
  return ok_status();
}

Rig perturb_calibration(const Rig& truth, const CalibrationError& e, std::uint64_t seed) {
  Rig rig = truth;
  if (!e.enabled()) return rig;
  const std::uint64_t key = hash_keys(seed, kCalibTag);
  for (std::size_t i = 0; i < rig.cameras.size(); ++i) {
    rig.cameras[i].T_rig_cam = truth.cameras[i].T_rig_cam *
                               error_pose(hash_combine(key, i), e.camera_rotation_deg, e.camera_translation_m);
  }
  if (rig.lidar) {
    rig.lidar->T_rig_lidar =
        truth.lidar->T_rig_lidar * error_pose(hash_combine(key, 0x6c69646172ULL), e.lidar_rotation_deg,
                                              e.lidar_translation_m);
  }
  return rig;
}

}  // namespace omnislam::sim
