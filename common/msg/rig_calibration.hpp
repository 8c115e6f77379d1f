// Conversions between the rig description (common/camera: models, T_rig_cam,
// valid area) and its wire form (msg::RigCalibration, msg::Transform). The
// replayer publishes a Rig this way; every service rebuilds the same Rig
// from the calibration it receives.
#pragma once

#include <string>
#include <string_view>

#include <Eigen/Geometry>

#include "common/camera/rig.hpp"
#include "common/core/result.hpp"
#include "common/core/time.hpp"
#include "common/msg/messages.hpp"

namespace omnislam::msg {

Transform to_msg(const Eigen::Isometry3d& T_parent_child);
/// Fails on a non-finite translation or a quaternion whose norm is not 1.
Result<Eigen::Isometry3d> from_msg(const Transform& t, std::string_view what);

/// ValidArea.max_angle_rad = pi (no limit) travels as max_fov_rad = 0.
RigCalibration to_msg(const Rig& rig, const std::string& rig_name, TimeNs stamp_ns);
/// Validates the message (msg::validate) and every camera model and its
/// parameters; errors name `what`, the camera and the field.
Result<Rig> from_msg(const RigCalibration& m, std::string_view what);

}  // namespace omnislam::msg
