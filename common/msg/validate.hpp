// Semantic checks of received messages, beyond what CDR decoding checks:
// sizes that must agree (pixels vs width/height/step, per-point arrays vs
// num_points), finite numbers, unit quaternions and bearings, enum values in
// range (CDR carries enums as plain 32-bit numbers). Every error names
// `what` (the topic) and the field.
#pragma once

#include <string_view>

#include "common/core/result.hpp"
#include "common/msg/messages.hpp"

namespace omnislam::msg {

/// Bytes per pixel of a raw encoding ("mono8" 1, "mono16" 2, "rgb8"/"bgr8" 3,
/// "rgba8"/"bgra8" 4); 0 for compressed ("jpeg", "png"); -1 when unknown.
int bytes_per_pixel(std::string_view encoding);

Status validate(const Image& m, std::string_view what);
Status validate(const PointCloud& m, std::string_view what);
Status validate(const RigCalibration& m, std::string_view what);
Status validate(const FeatureSet& m, std::string_view what);
Status validate(const DepthSet& m, std::string_view what);
Status validate(const RigPose& m, std::string_view what);
Status validate(const Transform& t, std::string_view what);

}  // namespace omnislam::msg
