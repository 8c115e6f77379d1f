// Reading and writing rig descriptions (no yaml-cpp in this header).
//
// Formats (every key documented in docs/camera-models.md):
// - Kalibr camchain YAML (cam0, cam1, ...: camera_model pinhole/omni/eucm/ds,
//   distortion_model radtan/equidistant/none, intrinsics, distortion_coeffs,
//   resolution, T_cn_cnm1). Kalibr gives only relative poses: the rig frame is
//   cam0's frame unless KalibrReadOptions::T_rig_cam0 says otherwise, and
//   p_cn = T_cn_cnm1 * p_cnm1 chains the rest.
// - Our rig YAML (omnislam_rig_version: 1): any model incl. equisolid, valid
//   areas, T_rig_cam per camera, optional LiDAR with T_rig_lidar.
// - CamOdoCal / OpenCV-YAML Mei calibrations (read only).
// Every error names the file, the key and the reason.
#pragma once

#include <string>

#include <Eigen/Geometry>

#include "common/camera/rig.hpp"
#include "common/core/result.hpp"

namespace omnislam {

struct KalibrReadOptions {
  /// Pose of cam0 in the rig frame (identity: the rig frame is cam0's).
  Eigen::Isometry3d T_rig_cam0 = Eigen::Isometry3d::Identity();
};

/// `source` names the input in error messages (the file path when reading).
Result<Rig> parse_kalibr_camchain(const std::string& text, const std::string& source,
                                  const KalibrReadOptions& options = {});
Result<Rig> read_kalibr_camchain(const std::string& path, const KalibrReadOptions& options = {});
/// Fails for models Kalibr cannot express (equisolid, pinhole-radtan with
/// k3 != 0). Valid areas and the LiDAR are not part of the format.
Result<std::string> format_kalibr_camchain(const Rig& rig);
Status write_kalibr_camchain(const Rig& rig, const std::string& path);

Result<Rig> parse_rig_yaml(const std::string& text, const std::string& source);
Result<Rig> read_rig_yaml(const std::string& path);
std::string format_rig_yaml(const Rig& rig);
Status write_rig_yaml(const Rig& rig, const std::string& path);

/// CamOdoCal "MEI" camera file (OpenCV YAML with a %YAML:1.0 header).
Result<RigCamera> parse_camodocal_yaml(const std::string& text, const std::string& source);
Result<RigCamera> read_camodocal_yaml(const std::string& path);

/// Checks a 4x4 pose: finite, last row (0 0 0 1), rotation orthonormal with
/// det +1 (tolerance 1e-6). Used by the readers; `what` names it in errors.
Result<Eigen::Isometry3d> make_pose(const Eigen::Matrix4d& T, const std::string& what);

}  // namespace omnislam
