// Synthetic geometry for the estimation tests: rigs built from common/camera
// models, random map points, noisy bearings with outliers.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "common/camera/default_cameras.hpp"
#include "common/camera/rig.hpp"
#include "fusion/estimation/bearing_observation.hpp"
#include "fusion/estimation/se3.hpp"

namespace omnislam::test {

using estimation::BearingObservation;
using estimation::RigExtrinsics;

/// Camera frame (x right, y down, z forward) looking along `forward` with
/// `down` as the image's y axis, centre at `centre` (rig frame).
inline Eigen::Isometry3d camera_pose(const Eigen::Vector3d& forward, const Eigen::Vector3d& down,
                                     const Eigen::Vector3d& centre) {
  const Eigen::Vector3d z = forward.normalized();
  const Eigen::Vector3d y = (down - down.dot(z) * z).normalized();
  const Eigen::Vector3d x = y.cross(z);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear().col(0) = x;
  T.linear().col(1) = y;
  T.linear().col(2) = z;
  T.translation() = centre;
  return T;
}

/// Ladybug-like: 5 equisolid fisheyes (up to 100 deg off-axis) in a ring,
/// one looking up, centres 4 cm from the rig centre. Rig frame z up.
inline Rig ladybug_rig() {
  Rig rig;
  ValidArea area;
  area.max_angle_rad = 100.0 * M_PI / 180.0;
  const Camera cam(Equisolid<double>::make_default(), 640, 640, area);
  for (int k = 0; k < 5; ++k) {
    const double a = 2.0 * M_PI * k / 5.0;
    const Eigen::Vector3d f(std::cos(a), std::sin(a), 0.0);
    rig.cameras.push_back({"cam" + std::to_string(k), cam, camera_pose(f, -Eigen::Vector3d::UnitZ(), 0.04 * f)});
  }
  rig.cameras.push_back({"cam5", cam,
                         camera_pose(Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitX(),
                                     Eigen::Vector3d(0.0, 0.0, 0.04))});
  return rig;
}

/// Car-like: two Kannala-Brandt fisheyes 3 m apart, front and rear.
inline Rig car_rig() {
  Rig rig;
  const Camera cam = make_default_camera<KannalaBrandt<double>>();
  rig.cameras.push_back({"front", cam,
                         camera_pose(Eigen::Vector3d::UnitX(), -Eigen::Vector3d::UnitZ(),
                                     Eigen::Vector3d(2.0, 0.0, 1.5))});
  rig.cameras.push_back({"rear", cam,
                         camera_pose(-Eigen::Vector3d::UnitX(), -Eigen::Vector3d::UnitZ(),
                                     Eigen::Vector3d(-1.0, 0.2, 1.5))});
  return rig;
}

inline RigExtrinsics extrinsics(const Rig& rig) {
  RigExtrinsics T;
  for (const RigCamera& c : rig.cameras) T.push_back(c.T_rig_cam);
  return T;
}

inline Eigen::Vector3d random_unit(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
}

/// Points at uniformly random directions around `centre`, distance in [dmin, dmax].
inline std::vector<Eigen::Vector3d> random_points(std::mt19937_64& rng, int n, const Eigen::Vector3d& centre,
                                                  double dmin, double dmax) {
  std::uniform_real_distribution<double> u(dmin, dmax);
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < n; ++i) pts.push_back(centre + u(rng) * random_unit(rng));
  return pts;
}

/// Adds isotropic tangent-plane noise of sigma [rad] per axis to a unit vector.
inline Eigen::Vector3d add_bearing_noise(const Eigen::Vector3d& b, double sigma, std::mt19937_64& rng) {
  if (sigma <= 0.0) return b;
  std::normal_distribution<double> n(0.0, sigma);
  const Eigen::Matrix<double, 3, 2> E = estimation::tangent_basis(b);
  const Eigen::Vector2d e(n(rng), n(rng));
  // Exact: rotate b by |e| towards E e.
  const double a = e.norm();
  if (a == 0.0) return b;
  return (std::cos(a) * b + std::sin(a) * (E * e) / a).normalized();
}

/// True when camera c of the rig sees p_world from T_world_rig (model + valid area).
inline bool visible(const Rig& rig, std::size_t c, const Eigen::Isometry3d& T_world_rig,
                    const Eigen::Vector3d& p_world, Eigen::Vector3d* bearing_cam) {
  const Eigen::Vector3d p_cam = (T_world_rig * rig.cameras[c].T_rig_cam).inverse() * p_world;
  Eigen::Vector2d uv;
  if (!rig.cameras[c].camera.project(p_cam, &uv)) return false;
  *bearing_cam = p_cam.normalized();
  return true;
}

struct SyntheticFrame {
  std::vector<BearingObservation> observations;
  std::vector<std::uint8_t> is_outlier;
};

/// Every visible (camera, point) pair, capped at max_obs (first come), with
/// noise sigma [rad] and a fraction of outliers (bearing replaced by a
/// random direction at least 3 deg away, still in front of the camera).
inline SyntheticFrame make_frame(const Rig& rig, const Eigen::Isometry3d& T_world_rig,
                                 const std::vector<Eigen::Vector3d>& points, double sigma,
                                 double outlier_fraction, std::mt19937_64& rng,
                                 std::size_t max_obs = 1000000) {
  SyntheticFrame f;
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  for (std::size_t i = 0; i < points.size() && f.observations.size() < max_obs; ++i) {
    for (std::size_t c = 0; c < rig.cameras.size() && f.observations.size() < max_obs; ++c) {
      Eigen::Vector3d b;
      if (!visible(rig, c, T_world_rig, points[i], &b)) continue;
      BearingObservation o;
      o.camera_index = static_cast<std::uint32_t>(c);
      o.feature_id = (static_cast<std::uint64_t>(c) << 56) | i;
      o.p_world = points[i];
      const bool outlier = u01(rng) < outlier_fraction;
      if (outlier) {
        Eigen::Vector3d r;
        do {
          r = random_unit(rng);
          if (r.z() < 0.2) r.z() = -r.z() + 0.2;
          r.normalize();
        } while (estimation::angle_between(r, b) < 3.0 * M_PI / 180.0);
        o.bearing_cam = r;
      } else {
        o.bearing_cam = add_bearing_noise(b, sigma, rng);
      }
      f.observations.push_back(o);
      f.is_outlier.push_back(outlier);
    }
  }
  return f;
}

/// T * Exp of a random perturbation with given rotation [rad] and translation [m] norms.
inline Eigen::Isometry3d perturb(const Eigen::Isometry3d& T, double rot_rad, double trans_m,
                                 std::mt19937_64& rng) {
  estimation::Vector6d d;
  d.head<3>() = trans_m * random_unit(rng);
  d.tail<3>() = rot_rad * random_unit(rng);
  Eigen::Isometry3d out = T;
  out.linear() = T.linear() * estimation::so3_exp(d.tail<3>());
  out.translation() = T.translation() + d.head<3>();
  return out;
}

inline Eigen::Isometry3d random_pose(std::mt19937_64& rng, double trans_m) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = estimation::so3_exp(std::uniform_real_distribution<double>(0.0, M_PI)(rng) * random_unit(rng));
  T.translation() = trans_m * random_unit(rng);
  return T;
}

}  // namespace omnislam::test
