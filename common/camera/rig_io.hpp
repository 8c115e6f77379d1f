// Reading and writing rig descriptions (no yaml-cpp in this header).
//
// Formats (every key documented in docs/camera-models.md):
// - Kalibr camchain YAML (cam0, cam1, ...: camera_model pinhole/omni/eucm/ds,
//   distortion_model radtan/equidistant/none, intrinsics, distortion_coeffs,
//   resolution, T_cn_cnm1; camchain-imucam.yaml adds T_cam_imu). With
//   T_cam_imu on cam0 the rig frame is the IMU (body) frame and each camera's
//   T_rig_cam is T_cam_imu^-1 (or chained from the previous camera by
//   T_cn_cnm1 when it has no T_cam_imu; when it has both they must agree).
//   Without it Kalibr gives only relative poses: the rig frame is cam0's
//   unless KalibrReadOptions::T_rig_cam0 says otherwise, and
//   p_cn = T_cn_cnm1 * p_cnm1 chains the rest.
// - LiDAR-camera extrinsics YAML (lidar_camera.yaml): T_cam_lidar or
//   T_lidar_cam, and the camera it refers to (docs/datasets.md).
// - Our rig YAML (omnislam_rig_version: 1): any model incl. equisolid, valid
//   areas, T_rig_cam per camera, optional LiDAR with T_rig_lidar.
// - CamOdoCal / OpenCV-YAML Mei calibrations (read only).
// - EuRoC sensor.yaml of a camera (read only).
// Every error names the file, the key and the reason.
#pragma once

#include <string>

#include <Eigen/Geometry>

#include "common/camera/rig.hpp"
#include "common/core/result.hpp"

namespace omnislam {

struct KalibrReadOptions {
  /// Pose of cam0 in the rig frame (identity: the rig frame is cam0's). Not
  /// used when the file has T_cam_imu (the rig frame is then the IMU's).
  Eigen::Isometry3d T_rig_cam0 = Eigen::Isometry3d::Identity();
};

/// `source` names the input in error messages (the file path when reading).
/// `rig_frame`, when given, receives which frame the rig frame is:
/// "imu (Kalibr T_cam_imu)" or "cam0".
Result<Rig> parse_kalibr_camchain(const std::string& text, const std::string& source,
                                  const KalibrReadOptions& options = {},
                                  std::string* rig_frame = nullptr);
Result<Rig> read_kalibr_camchain(const std::string& path, const KalibrReadOptions& options = {},
                                 std::string* rig_frame = nullptr);

/// The 4x4 transform under top-level `key` of a YAML file: 4 rows of 4
/// numbers (Kalibr) or a map with a row-major `data:` list of 16 (EuRoC
/// sensor.yaml `T_BS`, OpenCV matrices); checked by make_pose.
Result<Eigen::Isometry3d> read_yaml_pose(const std::string& path, const std::string& key);

/// A camera's EuRoC sensor.yaml: T_BS (sensor in the body frame: the rig
/// frame), resolution, camera_model pinhole, intrinsics [fu, fv, cu, cv],
/// distortion_model radial-tangential (-> pinhole-radtan, 4 or 5
/// coefficients) or equidistant (-> kannala-brandt), distortion_coefficients.
Result<RigCamera> read_euroc_camera_yaml(const std::string& path, const std::string& name);

/// A LiDAR-camera calibration: `T_cam_lidar` (p_cam = T_cam_lidar * p_lidar)
/// or `T_lidar_cam`, in either layout of read_yaml_pose, and optionally
/// `camera: cam<i>` (default cam0), the camera it is relative to.
struct LidarCameraExtrinsic {
  std::string camera = "cam0";
  Eigen::Isometry3d T_cam_lidar = Eigen::Isometry3d::Identity();
};
Result<LidarCameraExtrinsic> read_lidar_camera_yaml(const std::string& path);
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
