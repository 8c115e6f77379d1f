// Synthetic SelectedFeatures sequences with ground truth for the pose
// optimiser tests: a ladybug-like rig (5 equisolid fisheyes in a ring + one
// looking up, 4 cm lever arms) on a circular path through random points;
// bearings with 1 mrad noise and a few 5 deg outliers, LiDAR ranges
// (DEPTH_OK) on a fixed fraction of the points, a deterministic ORB-like
// descriptor per feature. Everything (bearings, truth) uses the rig rebuilt
// from its calibration message, i.e. what the service sees.
#pragma once

#include <cmath>
#include <cstdint>
#include <map>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "common/camera/camera.hpp"
#include "common/camera/equisolid.hpp"
#include "common/camera/rig.hpp"
#include "common/msg/rig_calibration.hpp"
#include "common/msg/trace.hpp"
#include "services/pose_optimiser/optimiser_node.hpp"

namespace omnislam::optimiser::testing {

inline constexpr double kDeg = M_PI / 180.0;
inline constexpr TimeNs kStart = 1'700'000'000'000'000'000;
inline constexpr TimeNs kFramePeriod = 100'000'000;

struct SequenceConfig {
  int frames = 60;
  int num_points = 260;
  double step_m = 0.25;  // per frame
  double radius_m = 8.0;
  double bearing_sigma_rad = 1e-3;
  double outlier_fraction = 0.05;
  double lidar_fraction = 0.3;
  double range_sigma_m = 0.03;
  double max_distance_m = 15.0;
  std::uint64_t seed = 7;
};

struct Sequence {
  msg::RigCalibration calibration;
  Rig rig;  // rebuilt from `calibration`
  std::vector<Eigen::Isometry3d> T_world_rig;  // truth, frame 0 = identity
  std::vector<Eigen::Vector3d> p_world;        // truth, by point index
  std::vector<msg::SelectedFeatures> frames;
};

inline Eigen::Isometry3d camera_pose(const Eigen::Vector3d& forward, const Eigen::Vector3d& down,
                                     const Eigen::Vector3d& centre) {
  const Eigen::Vector3d z = forward.normalized();
  const Eigen::Vector3d y = (down - down.dot(z) * z).normalized();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear().col(0) = y.cross(z);
  T.linear().col(1) = y;
  T.linear().col(2) = z;
  T.translation() = centre;
  return T;
}

inline Rig ladybug_rig() {
  Rig rig;
  ValidArea area;
  area.max_angle_rad = 100.0 * kDeg;
  const Camera cam(Equisolid<double>::make_default(), 640, 640, area);
  for (int k = 0; k < 5; ++k) {
    const double a = 2.0 * M_PI * k / 5.0;
    const Eigen::Vector3d f(std::cos(a), std::sin(a), 0.0);
    rig.cameras.push_back({"cam" + std::to_string(k), cam, camera_pose(f, -Eigen::Vector3d::UnitZ(), 0.04 * f)});
  }
  rig.cameras.push_back({"cam5", cam, camera_pose(Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitX(),
                                                  Eigen::Vector3d(0.0, 0.0, 0.04))});
  return rig;
}

/// Deterministic 32-byte descriptor of a feature.
inline std::vector<std::uint8_t> descriptor_of(std::uint64_t feature_id) {
  std::vector<std::uint8_t> d(32);
  std::uint64_t x = feature_id * 0x9E3779B97F4A7C15ULL + 1;
  for (auto& b : d) {
    x ^= x >> 29;
    x *= 0xBF58476D1CE4E5B9ULL;
    b = static_cast<std::uint8_t>(x >> 56);
  }
  return d;
}

inline std::uint64_t feature_id(std::size_t camera, std::size_t point) {
  return (static_cast<std::uint64_t>(camera) << 56) | point;
}

inline Sequence make_sequence(const SequenceConfig& cfg = {}) {
  Sequence s;
  s.calibration = msg::to_msg(ladybug_rig(), "optimiser_test_rig", kStart);
  auto rig = msg::from_msg(s.calibration, "calibration");
  if (!rig) throw std::runtime_error(rig.message());
  s.rig = *rig;
  std::mt19937_64 rng(cfg.seed);
  std::vector<Eigen::Isometry3d> T_scene_rig;
  for (int k = 0; k < cfg.frames; ++k) {
    const double a = k * cfg.step_m / cfg.radius_m;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = Eigen::Vector3d(cfg.radius_m * std::cos(a), cfg.radius_m * std::sin(a), 0.1 * std::sin(0.3 * k));
    const double yaw = a + M_PI / 2 + 0.1 * std::sin(0.17 * k);
    T.linear() = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                  Eigen::AngleAxisd(2.0 * kDeg * std::sin(0.21 * k), Eigen::Vector3d::UnitY()))
                     .toRotationMatrix();
    T_scene_rig.push_back(T);
  }
  const Eigen::Isometry3d T_world_scene = T_scene_rig[0].inverse();
  for (const auto& T : T_scene_rig) s.T_world_rig.push_back(T_world_scene * T);
  std::uniform_real_distribution<double> ur(2.0, 2.0 * cfg.radius_m - 2.0), ua(0.0, 2.0 * M_PI), uz(-1.5, 4.0);
  for (int i = 0; i < cfg.num_points; ++i) {
    const double r = ur(rng), a = ua(rng);
    s.p_world.push_back(T_world_scene * Eigen::Vector3d(r * std::cos(a), r * std::sin(a), uz(rng)));
  }
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::normal_distribution<double> n01(0.0, 1.0);
  auto noisy = [&](const Eigen::Vector3d& b, double sigma) {
    Eigen::Vector3d e1 = b.unitOrthogonal(), e2 = b.cross(e1);
    const Eigen::Vector2d e(sigma * n01(rng), sigma * n01(rng));
    const double ang = e.norm();
    if (ang == 0.0) return b;
    return Eigen::Vector3d(std::cos(ang) * b + std::sin(ang) * (e.x() * e1 + e.y() * e2) / ang).normalized();
  };
  for (int k = 0; k < cfg.frames; ++k) {
    msg::SelectedFeatures m;
    m.trace().exposure_ns(kStart + k * kFramePeriod);
    m.trace().frame_seq(static_cast<std::uint64_t>(k));
    msg::add_stage(m.trace(), "budget", kStart + k * kFramePeriod + 30'000'000);
    m.num_cameras_in_frame(static_cast<std::uint32_t>(s.rig.cameras.size()));
    for (std::size_t i = 0; i < s.p_world.size(); ++i) {
      if ((s.p_world[i] - s.T_world_rig[k].translation()).norm() > cfg.max_distance_m) continue;
      for (std::size_t c = 0; c < s.rig.cameras.size(); ++c) {
        const Eigen::Isometry3d T_world_cam = s.T_world_rig[k] * s.rig.cameras[c].T_rig_cam;
        const Eigen::Vector3d p_cam = T_world_cam.inverse() * s.p_world[i];
        Eigen::Vector2d uv;
        if (!s.rig.cameras[c].camera.project(p_cam, &uv)) continue;
        const bool outlier = u01(rng) < cfg.outlier_fraction;
        const Eigen::Vector3d b = noisy(p_cam.normalized(), outlier ? 5.0 * kDeg : cfg.bearing_sigma_rad);
        msg::Observation o;
        o.camera_index(static_cast<std::uint32_t>(c));
        o.feature_id(feature_id(c, i));
        o.u(static_cast<float>(uv.x()));
        o.v(static_cast<float>(uv.y()));
        o.bearing_cam({static_cast<float>(b.x()), static_cast<float>(b.y()), static_cast<float>(b.z())});
        o.age(static_cast<std::uint32_t>(k));
        o.score(10.0f);
        if (static_cast<double>(i % 100) < 100.0 * cfg.lidar_fraction) {
          o.range_m(static_cast<float>(p_cam.norm() + cfg.range_sigma_m * n01(rng)));
          o.range_sigma_m(static_cast<float>(cfg.range_sigma_m));
          o.depth_status(msg::DEPTH_OK);
        } else {
          o.depth_status(msg::DEPTH_NO_RETURN);
        }
        o.descriptor(descriptor_of(o.feature_id()));
        m.observations().push_back(o);
      }
    }
    s.frames.push_back(std::move(m));
  }
  return s;
}

/// Counters summed, gauges set (the NodeSink convention), warnings kept.
struct RecordingSink {
  std::map<std::string, std::uint64_t> counters;
  std::vector<std::string> warnings;
  NodeSink sink() {
    NodeSink s;
    s.count = [this](const std::string& c, std::uint64_t n) { counters[c] += n; };
    s.gauge = [this](const std::string& c, std::uint64_t v) { counters[c] = v; };
    s.warn = [this](const std::string& m) { warnings.push_back(m); };
    return s;
  }
  std::uint64_t operator[](const std::string& c) const {
    auto it = counters.find(c);
    return it == counters.end() ? 0 : it->second;
  }
};

inline Eigen::Isometry3d pose_of(const msg::RigPose& p) {
  auto T = msg::from_msg(p.T_world_rig(), "pose");
  return T ? *T : Eigen::Isometry3d::Identity();
}
inline double translation_error_m(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return (a.translation() - b.translation()).norm();
}
inline double rotation_error_rad(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle();
}

/// Applies one MapPoints message to a map kept by id (as a subscriber would).
inline void apply_map_points(const msg::MapPoints& m, std::map<std::uint64_t, msg::MapPoint>* map) {
  if (m.full_snapshot()) map->clear();
  for (const auto& p : m.points()) (*map)[p.id()] = p;
  for (auto id : m.removed_ids()) map->erase(id);
}

}  // namespace omnislam::optimiser::testing
