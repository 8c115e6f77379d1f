// A sensor rig: N cameras and optionally one LiDAR, each with its pose in the
// rig frame. T_rig_cam maps p_cam -> p_rig (p_rig = T_rig_cam * p_cam).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "common/camera/camera.hpp"

namespace omnislam {

struct RigCamera {
  std::string name;
  Camera camera;
  Eigen::Isometry3d T_rig_cam = Eigen::Isometry3d::Identity();
};

struct RigLidar {
  std::string name;
  Eigen::Isometry3d T_rig_lidar = Eigen::Isometry3d::Identity();
};

struct Rig {
  std::vector<RigCamera> cameras;
  std::optional<RigLidar> lidar;
};

}  // namespace omnislam
