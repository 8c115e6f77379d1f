// Readable text for every message of the contract (the CLI's `topic echo`,
// `pose`, `status`). Large payloads (pixels, points, feature lists) are
// summarised; `full` prints every element of the lists.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/core/result.hpp"
#include "common/msg/messages.hpp"

namespace omnislam::cli {

std::string describe(const msg::Image& m, bool full);
std::string describe(const msg::RigCalibration& m, bool full);
std::string describe(const msg::PointCloud& m, bool full);
std::string describe(const msg::FeatureSet& m, bool full);
std::string describe(const msg::DepthSet& m, bool full);
std::string describe(const msg::BudgetQuota& m, bool full);
std::string describe(const msg::SelectedFeatures& m, bool full);
std::string describe(const msg::TrackingFeedback& m, bool full);
std::string describe(const msg::RigPose& m, bool full);
std::string describe(const msg::Keyframe& m, bool full);
std::string describe(const msg::MapPoints& m, bool full);
std::string describe(const msg::Health& m, bool full);
std::string describe(const msg::FrameAck& m, bool full);

/// One line for a pose: stamp, position, rotation (quaternion xyzw), state, inliers.
std::string pose_line(const msg::RigPose& m);

/// Decodes `cdr` as the contract type named `type_name` and describes it;
/// an error names the topic and the problem (unknown type, malformed bytes).
Result<std::string> describe_cdr(const std::string& type_name, const std::vector<std::uint8_t>& cdr,
                                 const std::string& topic, bool full);

}  // namespace omnislam::cli
