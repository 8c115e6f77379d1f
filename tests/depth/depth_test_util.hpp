// Helpers shared by the depth tests: rigs, camera poses, feature grids.
#pragma once

#include <vector>

#include <Eigen/Geometry>

#include "common/camera/camera.hpp"
#include "common/camera/rig.hpp"

namespace omnislam::depth::testing {

/// Camera optical frame looking along +x of the parent (x right = -y, y down = -z),
/// turned by yaw about +z and pitched up by `pitch`, at `position`.
inline Eigen::Isometry3d looking(double yaw, double pitch, const Eigen::Vector3d& position = Eigen::Vector3d::Zero()) {
  Eigen::Matrix3d R0;
  R0.col(0) = -Eigen::Vector3d::UnitY();
  R0.col(1) = -Eigen::Vector3d::UnitZ();
  R0.col(2) = Eigen::Vector3d::UnitX();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(-pitch, Eigen::Vector3d::UnitY()))
                   .toRotationMatrix() *
               R0;
  T.translation() = position;
  return T;
}

inline Rig make_rig(const std::vector<std::pair<Camera, Eigen::Isometry3d>>& cams,
                    const Eigen::Isometry3d& T_rig_lidar = Eigen::Isometry3d::Identity()) {
  Rig rig;
  int i = 0;
  for (const auto& [cam, T] : cams) {
    RigCamera rc;
    rc.name = "cam" + std::to_string(i++);
    rc.camera = cam;
    rc.T_rig_cam = T;
    rig.cameras.push_back(rc);
  }
  rig.lidar = RigLidar{"lidar0", T_rig_lidar};
  return rig;
}

struct FeatureGrid {
  std::vector<Eigen::Vector2d> uv;
  std::vector<Eigen::Vector3f> bearing_cam;
};

/// Pixels every `step` px over the image whose unprojection is valid.
inline FeatureGrid feature_grid(const Camera& cam, int step) {
  FeatureGrid g;
  for (int v = step / 2; v < cam.height(); v += step)
    for (int u = step / 2; u < cam.width(); u += step) {
      Eigen::Vector3d b;
      if (!cam.unproject(Eigen::Vector2d(u, v), &b)) continue;
      g.uv.emplace_back(u, v);
      g.bearing_cam.push_back(b.cast<float>());
    }
  return g;
}

}  // namespace omnislam::depth::testing
