// Closed-form scenes for depth tests: infinite planes and finite vertical
// cylinders, ray-cast exactly, and a spinning LiDAR that samples them (each
// point measured at its own time from its own pose, as a real sweep).
#pragma once

#include <cmath>
#include <functional>
#include <optional>
#include <random>
#include <vector>

#include <Eigen/Geometry>

#include "fusion/depth/depth_types.hpp"

namespace omnislam::depth::testing {

struct Scene {
  struct Plane {
    Eigen::Vector3d n;  ///< unit normal
    double d;           ///< n . p = d
  };
  struct Cylinder {
    Eigen::Vector2d centre;  ///< (x, y) of the axis
    double radius;
    double z0, z1;  ///< vertical extent
  };
  std::vector<Plane> planes;
  std::vector<Cylinder> cylinders;

  /// Smallest t > 1e-6 with origin + t dir on a surface (dir unit), or none.
  std::optional<double> raycast(const Eigen::Vector3d& o, const Eigen::Vector3d& dir) const {
    double best = INFINITY;
    for (const Plane& p : planes) {
      const double nd = p.n.dot(dir);
      if (std::abs(nd) < 1e-12) continue;
      const double t = (p.d - p.n.dot(o)) / nd;
      if (t > 1e-6 && t < best) best = t;
    }
    for (const Cylinder& c : cylinders) {
      const Eigen::Vector2d oc = o.head<2>() - c.centre;
      const Eigen::Vector2d d2 = dir.head<2>();
      const double a = d2.squaredNorm();
      if (a < 1e-15) continue;
      const double b = 2 * oc.dot(d2);
      const double cc = oc.squaredNorm() - c.radius * c.radius;
      const double disc = b * b - 4 * a * cc;
      if (disc < 0) continue;
      const double t = (-b - std::sqrt(disc)) / (2 * a);
      const double z = o.z() + t * dir.z();
      if (t > 1e-6 && t < best && z >= c.z0 && z <= c.z1) best = t;
    }
    if (!std::isfinite(best)) return std::nullopt;
    return best;
  }
};

/// A spinning multi-beam LiDAR: `rings` beams evenly between el_min and
/// el_max [rad], `azimuths` firings per revolution, one revolution per
/// `period_ns`, starting at azimuth 0 (+x) at the stamp.
struct SpinningLidar {
  int rings = 32;
  double el_min = -0.5;
  double el_max = 0.2;
  int azimuths = 1800;
  TimeNs period_ns = 100'000'000;
  double range_noise_m = 0;
  double max_range_m = 150;
};

/// T_world_lidar at time t [ns].
using PoseAt = std::function<Eigen::Isometry3d(TimeNs)>;

inline LidarScan simulate_scan(const Scene& scene, const SpinningLidar& l, const PoseAt& T_world_lidar,
                               TimeNs stamp_ns, std::uint64_t seq = 0, unsigned seed = 1) {
  LidarScan s;
  s.stamp_ns = stamp_ns;
  s.seq = seq;
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  for (int j = 0; j < l.azimuths; ++j) {
    const auto offset = static_cast<std::int32_t>(l.period_ns * j / l.azimuths);
    const Eigen::Isometry3d T = T_world_lidar(stamp_ns + offset);
    const double az = 2 * M_PI * j / l.azimuths;
    for (int r = 0; r < l.rings; ++r) {
      const double el = l.rings == 1 ? l.el_min : l.el_min + (l.el_max - l.el_min) * r / (l.rings - 1);
      const Eigen::Vector3d d_lidar(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
      const Eigen::Vector3d d_world = T.linear() * d_lidar;
      auto t = scene.raycast(T.translation(), d_world);
      if (!t || *t > l.max_range_m) continue;
      const double range = *t + (l.range_noise_m > 0 ? l.range_noise_m * noise(rng) : 0.0);
      s.p_lidar.push_back((range * d_lidar).cast<float>());
      s.time_offset_ns.push_back(offset);
      s.ring.push_back(static_cast<std::uint16_t>(r));
    }
  }
  return s;
}

/// A room: the inside of an axis-aligned box [-a, a] x [-b, b] x [z0, z1].
inline Scene box_room(double a, double b, double z0, double z1) {
  Scene s;
  s.planes = {{Eigen::Vector3d::UnitX(), a},  {-Eigen::Vector3d::UnitX(), a}, {Eigen::Vector3d::UnitY(), b},
              {-Eigen::Vector3d::UnitY(), b}, {Eigen::Vector3d::UnitZ(), z1}, {-Eigen::Vector3d::UnitZ(), -z0}};
  return s;
}

}  // namespace omnislam::depth::testing
