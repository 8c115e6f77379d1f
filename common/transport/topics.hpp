// Topic names of the running system (docs/topics.md describes each).
#pragma once

#include <string>

namespace omnislam::topics {

inline constexpr const char* kRigCalibration = "omnislam/rig/calibration";  ///< RigCalibration, "calibration"
inline constexpr const char* kLidarScan = "omnislam/lidar/scan";            ///< PointCloud, "sensor"
inline constexpr const char* kBudgetQuota = "omnislam/budget/quota";        ///< BudgetQuota, "state"
inline constexpr const char* kSelectedFeatures = "omnislam/budget/selected";  ///< SelectedFeatures, "state"
inline constexpr const char* kTrackingFeedback = "omnislam/optimiser/feedback";  ///< TrackingFeedback, "state"
inline constexpr const char* kRigPose = "omnislam/rig/pose";                ///< RigPose, "state"
inline constexpr const char* kKeyframe = "omnislam/rig/keyframe";           ///< Keyframe, "state"
inline constexpr const char* kMapPoints = "omnislam/map/points";            ///< MapPoints, "state"
inline constexpr const char* kHealth = "omnislam/health";                   ///< Health, "health"
inline constexpr const char* kFrameAck = "omnislam/replay/ack";             ///< FrameAck, "state"

/// omnislam/cam/<i>/image: Image, "sensor"
inline std::string camera_image(int camera_index) {
  return "omnislam/cam/" + std::to_string(camera_index) + "/image";
}
/// omnislam/cam/<i>/features: FeatureSet, "state"
inline std::string camera_features(int camera_index) {
  return "omnislam/cam/" + std::to_string(camera_index) + "/features";
}
/// omnislam/cam/<i>/depth: DepthSet, "state"
inline std::string camera_depth(int camera_index) {
  return "omnislam/cam/" + std::to_string(camera_index) + "/depth";
}

}  // namespace omnislam::topics
