// A spinning multi-beam LiDAR in a sim::World.
//
// LiDAR frame: x forward, y left, z up (the spin axis). The head turns
// counter-clockwise seen from above (azimuth from +x towards +y) once per
// 1 / rate_hz; a sweep has `azimuth_steps` columns, all beams of a column
// fire together at t_col = t_start + col / azimuth_steps / rate_hz. Each
// point is the range measured from the LiDAR pose *at its own firing time*
// (so a moving rig gives a skewed scan that de-skewing must correct), with
// Gaussian range noise, random dropouts and an intensity from the surface
// albedo and incidence angle. Sky (nothing within max range) gives no point.
//
//   sim::LidarModel lidar;             // 32 beams, 10 Hz, -25..+15 deg
//   auto scan = sim::simulate_scan(world, lidar, trajectory, T_rig_lidar, t_ns, seed);
//   // scan.p_lidar[i] in the LiDAR frame at time scan.stamp_ns + scan.time_s[i] s
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Geometry>

#include "common/core/result.hpp"
#include "common/core/time.hpp"
#include "fusion/sim/trajectory.hpp"
#include "fusion/sim/world.hpp"

namespace omnislam::sim {

struct LidarModel {
  int beams = 32;
  /// Elevation of each beam, rad, ascending; empty: `beams` angles evenly
  /// from min_elevation_deg to max_elevation_deg.
  std::vector<double> elevations_rad;
  double min_elevation_deg = -25.0;
  double max_elevation_deg = 15.0;
  int azimuth_steps = 1024;      ///< columns per revolution
  double rate_hz = 10.0;         ///< revolutions per second
  double range_noise_m = 0.02;   ///< sigma of the Gaussian range noise
  double dropout_prob = 0.01;    ///< probability that a return is lost
  double min_range_m = 0.5;
  double max_range_m = 100.0;
  bool instantaneous = false;    ///< true: every point at t_start (no motion skew)

  /// Names the bad key ("lidar.beams: must be in [1, 256], got 0").
  Status validate() const;
  /// The beam elevations actually used (rad, one per beam).
  std::vector<double> elevations() const;
  TimeNs period_ns() const { return static_cast<TimeNs>(1e9 / rate_hz + 0.5); }
};

struct LidarScan {
  TimeNs stamp_ns = 0;                 ///< sweep start
  std::vector<Eigen::Vector3f> p_lidar;  ///< m, LiDAR frame at the point's own time
  std::vector<float> intensity;        ///< [0, 255]
  std::vector<float> time_s;           ///< seconds since stamp_ns, in [0, 1 / rate_hz)
  std::vector<std::uint16_t> ring;     ///< beam index, 0 = lowest elevation

  std::size_t size() const { return p_lidar.size(); }
};

/// Unit direction of beam `ring` at column `col` in the LiDAR frame.
Eigen::Vector3d lidar_direction(const LidarModel& model, const std::vector<double>& elevations,
                                int ring, int col);

/// One sweep starting at t_start_ns. Deterministic in (seed, t_start_ns).
LidarScan simulate_scan(const World& world, const LidarModel& model, const Trajectory& trajectory,
                        const Eigen::Isometry3d& T_rig_lidar, TimeNs t_start_ns,
                        std::uint64_t seed);

}  // namespace omnislam::sim
