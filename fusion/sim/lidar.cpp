#include "fusion/sim/lidar.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "fusion/sim/procedural.hpp"

namespace omnislam::sim {

Status LidarModel::validate() const {
  if (!(beams >= 1 && beams <= 256)) {
    return fail(fmt::format("lidar.beams: must be in [1, 256], got {}", beams));
  }
  if (!elevations_rad.empty()) {
    if (static_cast<int>(elevations_rad.size()) != beams) {
      return fail(fmt::format("lidar.elevations: {} angles given for {} beams",
                              elevations_rad.size(), beams));
    }
    for (std::size_t i = 0; i < elevations_rad.size(); ++i) {
      if (!(std::fabs(elevations_rad[i]) < M_PI / 2)) {
        return fail(fmt::format("lidar.elevations[{}]: must be within (-90, 90) deg", i));
      }
      if (i > 0 && !(elevations_rad[i] > elevations_rad[i - 1])) {
        return fail(fmt::format("lidar.elevations[{}]: must be ascending", i));
      }
    }
  } else if (!(min_elevation_deg > -90.0 && max_elevation_deg < 90.0 &&
               (min_elevation_deg < max_elevation_deg || beams == 1))) {
    return fail(fmt::format(
        "lidar.min_elevation_deg/max_elevation_deg: need -90 < min < max < 90, got {} / {}",
        min_elevation_deg, max_elevation_deg));
  }
  if (!(azimuth_steps >= 16 && azimuth_steps <= 16384)) {
    return fail(fmt::format("lidar.azimuth_steps: must be in [16, 16384], got {}", azimuth_steps));
  }
  if (!(rate_hz > 0.0 && rate_hz <= 100.0)) {
    return fail(fmt::format("lidar.rate_hz: must be in (0, 100], got {}", rate_hz));
  }
  if (!(range_noise_m >= 0.0 && range_noise_m <= 1.0)) {
    return fail(fmt::format("lidar.range_noise_m: must be in [0, 1] m, got {}", range_noise_m));
  }
  if (!(dropout_prob >= 0.0 && dropout_prob < 1.0)) {
    return fail(fmt::format("lidar.dropout_prob: must be in [0, 1), got {}", dropout_prob));
  }
  if (!(min_range_m >= 0.0 && max_range_m > min_range_m)) {
    return fail(fmt::format("lidar.min_range_m/max_range_m: need 0 <= min < max, got {} / {}",
                            min_range_m, max_range_m));
  }
  return ok_status();
}

std::vector<double> LidarModel::elevations() const {
  if (!elevations_rad.empty()) return elevations_rad;
  std::vector<double> e(beams);
  for (int i = 0; i < beams; ++i) {
    const double a = beams == 1 ? 0.5 : static_cast<double>(i) / (beams - 1);
    e[i] = (min_elevation_deg + a * (max_elevation_deg - min_elevation_deg)) * M_PI / 180.0;
  }
  return e;
}

Eigen::Vector3d lidar_direction(const LidarModel& model, const std::vector<double>& elevations,
                                int ring, int col) {
  const double az = 2.0 * M_PI * col / model.azimuth_steps;
  const double el = elevations[ring];
  return Eigen::Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
}

LidarScan simulate_scan(const World& world, const LidarModel& model, const Trajectory& trajectory,
                        const Eigen::Isometry3d& T_rig_lidar, TimeNs t_start_ns,
                        std::uint64_t seed) {
  LidarScan scan;
  scan.stamp_ns = t_start_ns;
  const std::vector<double> el = model.elevations();
  const double period_s = 1.0 / model.rate_hz;
  const std::uint64_t key =
      hash_keys(seed, 0x6c69646172ULL, static_cast<std::uint64_t>(t_start_ns));
  const std::size_t reserve = static_cast<std::size_t>(model.beams) * model.azimuth_steps;
  scan.p_lidar.reserve(reserve);
  scan.intensity.reserve(reserve);
  scan.time_s.reserve(reserve);
  scan.ring.reserve(reserve);
  for (int col = 0; col < model.azimuth_steps; ++col) {
    const double t_rel = model.instantaneous ? 0.0 : period_s * col / model.azimuth_steps;
    const TimeNs t = t_start_ns + static_cast<TimeNs>(std::llround(t_rel * 1e9));
    const Eigen::Isometry3d T_world_lidar = trajectory.T_world_rig(t) * T_rig_lidar;
    const Eigen::Vector3d origin = T_world_lidar.translation();
    for (int ring = 0; ring < model.beams; ++ring) {
      const Eigen::Vector3d dir_lidar = lidar_direction(model, el, ring, col);
      const Eigen::Vector3d dir_world = T_world_lidar.linear() * dir_lidar;
      Hit hit;
      if (!world.raycast(origin, dir_world, &hit, model.max_range_m)) continue;
      const std::uint64_t h =
          hash_combine(key, static_cast<std::uint64_t>(col) * 1024 + static_cast<std::uint64_t>(ring));
      if (to_unit(h) < model.dropout_prob) continue;
      const double r = hit.range + model.range_noise_m * to_normal(mix64(h));
      if (r < model.min_range_m || r > model.max_range_m) continue;
      const double cos_inc = std::fabs(hit.normal_world.dot(dir_world));
      scan.p_lidar.push_back((r * dir_lidar).cast<float>());
      scan.intensity.push_back(static_cast<float>(255.0 * hit.albedo * (0.3 + 0.7 * cos_inc)));
      scan.time_s.push_back(static_cast<float>(static_cast<double>(t - t_start_ns) * 1e-9));
      scan.ring.push_back(static_cast<std::uint16_t>(ring));
    }
  }
  return scan;
}

}  // namespace omnislam::sim
