// A synthetic rig and scene for the budget tests: N cameras on a horizontal
// ring (yaw 360/N apart, 10 cm from the centre, +z optical axis turned to
// look outwards), scene points all round the rig at 2..40 m; every camera
// sees the points within its half field of view, so neighbouring cameras see
// the same points in their overlap (true duplicates). Deterministic (seeded).
#pragma once

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include <Eigen/Geometry>

#include "fusion/budget/budget_types.hpp"

namespace omnislam::budget::testing {

/// Camera looking along rig direction yaw (rig: x forward, y left, z up;
/// camera: x right, y down, z optical axis).
inline Eigen::Isometry3d ring_camera(double yaw, double radius = 0.1, double pitch = 0.0) {
  const Eigen::Vector3d z(std::cos(yaw) * std::cos(pitch), std::sin(yaw) * std::cos(pitch), std::sin(pitch));
  const Eigen::Vector3d up(0, 0, 1);
  Eigen::Vector3d x = z.cross(up);
  if (x.norm() < 1e-6) x = Eigen::Vector3d(0, -1, 0);
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear().col(0) = x;
  T.linear().col(1) = y;
  T.linear().col(2) = z;
  T.translation() = radius * Eigen::Vector3d(std::cos(yaw), std::sin(yaw), 0);
  return T;
}

inline std::vector<Eigen::Isometry3d> ring_rig(int n) {
  std::vector<Eigen::Isometry3d> T;
  for (int c = 0; c < n; ++c) T.push_back(ring_camera(2 * M_PI * c / n));
  return T;
}

struct ScenePoint {
  Eigen::Vector3d p_rig;
  bool lidar = false;  ///< the LiDAR sees it (depth OK)
  float score = 0;
};

inline std::vector<ScenePoint> scene(int n, std::uint64_t seed, double lidar_fraction = 0.5) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g;
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<ScenePoint> s;
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3d d(g(rng), g(rng), 0.6 * g(rng));
    d.normalize();
    ScenePoint p;
    p.p_rig = d * (2.0 + 38.0 * u(rng));
    p.lidar = u(rng) < lidar_fraction;
    p.score = static_cast<float>(5 + 95 * u(rng));
    s.push_back(p);
  }
  return s;
}

/// What camera c sees of the scene (half field of view `half_fov`): one
/// candidate per visible point, id = camera << 56 | point index, `age` for all.
inline CameraCandidates observe(const std::vector<ScenePoint>& pts, const Eigen::Isometry3d& T_rig_cam, int camera,
                                double half_fov, std::uint32_t age, std::size_t max_count = SIZE_MAX) {
  CameraCandidates cc;
  cc.present = true;
  const Eigen::Isometry3d T_cam_rig = T_rig_cam.inverse();
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const Eigen::Vector3d p_cam = T_cam_rig * pts[i].p_rig;
    const double r = p_cam.norm();
    if (p_cam.z() / r < std::cos(half_fov)) continue;
    ++cc.num_live;
    if (cc.candidates.size() >= max_count) continue;
    Candidate k;
    k.id = (static_cast<std::uint64_t>(camera) << 56) | i;
    k.bearing_cam = (p_cam / r).cast<float>();
    k.age = age;
    k.score = pts[i].score;
    k.depth_ok = pts[i].lidar;
    k.range_m = pts[i].lidar ? static_cast<float>(r) : 0.0f;
    cc.candidates.push_back(k);
  }
  return cc;
}

}  // namespace omnislam::budget::testing
