// Sensor rigs for the simulator: named presets and rigs read from a rig YAML.
//
// Rig frame: x forward, y left, z up (vehicle). Camera frames: x right,
// y down, z along the optical axis. Presets (full-resolution sizes; `scale`
// multiplies the image size and intrinsics, e.g. 0.25):
//   ladybug5        5 horizontal cameras every 72 deg + 1 looking up,
//                   kannala-brandt, 1616x1232, ~125 x 95 deg each
//   theta_dual      2 back-to-back equisolid lenses, 190 deg each, 960x960
//   stereo_pinhole  2 forward pinhole-radtan cameras, 752x480, 0.12 m baseline
//   nuscenes6       6 pinhole cameras around a car, 1600x900 (nuScenes layout)
// Every preset has a LiDAR ("lidar0", 32 beams by default).
#pragma once

#include <string>
#include <vector>

#include "common/camera/rig.hpp"
#include "common/core/result.hpp"
#include "fusion/sim/lidar.hpp"

namespace omnislam::sim {

struct SimRig {
  std::string name;   ///< preset name or rig file path
  Rig rig;            ///< cameras (+ rig.lidar: the LiDAR pose; none = no scans)
  LidarModel lidar;   ///< the LiDAR's beams, rate, noise
};

/// "ladybug5", "theta_dual", "stereo_pinhole", "nuscenes6".
std::vector<std::string> preset_names();

/// A preset at `scale` in (0, 4] (image sizes rounded to whole pixels).
/// Errors name the bad preset / scale.
Result<SimRig> make_preset(const std::string& name, double scale = 1.0);

/// A rig from our rig YAML (read_rig_yaml); without a `lidar:` entry the rig
/// has no LiDAR. Errors name the file and key.
Result<SimRig> load_rig(const std::string& rig_yaml_path);

/// The rotation of a camera whose optical axis (z) is `z_rig` and whose
/// image x axis is `x_rig` (both in the rig frame, orthogonalised).
Eigen::Matrix3d camera_rotation(const Eigen::Vector3d& z_rig, const Eigen::Vector3d& x_rig);

}  // namespace omnislam::sim
