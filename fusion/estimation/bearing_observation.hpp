// The estimator's input: a 2D-3D association seen as a bearing.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "common/core/result.hpp"

namespace omnislam::estimation {

/// One camera's observation of a known map point.
struct BearingObservation {
  std::uint32_t camera_index = 0;  ///< index into the rig's T_rig_cam
  std::uint64_t feature_id = 0;    ///< carried through (feedback, bookkeeping)
  Eigen::Vector3d bearing_cam = Eigen::Vector3d::UnitZ();  ///< unit vector in the camera frame
  Eigen::Vector3d p_world = Eigen::Vector3d::Zero();       ///< the map point [m]
  double weight = 1.0;  ///< information scale: sigma_i = bearing_sigma_rad / sqrt(weight), > 0
};

/// The rig's camera extrinsics, T_rig_cam[i] maps p_cam -> p_rig.
using RigExtrinsics = std::vector<Eigen::Isometry3d>;

/// Checks every observation: camera index inside the rig, finite unit
/// bearing (|norm - 1| <= 1e-3), finite point, finite weight > 0. The error
/// names the observation index and the field.
Status validate_observations(const std::vector<BearingObservation>& observations,
                             const RigExtrinsics& T_rig_cam);

/// Angle [rad] between the observed bearing and the direction from camera
/// `obs.camera_index`'s centre to obs.p_world under T_world_rig.
double angular_error_rad(const BearingObservation& obs, const RigExtrinsics& T_rig_cam,
                         const Eigen::Isometry3d& T_world_rig);

}  // namespace omnislam::estimation
