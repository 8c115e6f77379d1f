// The topics of the running system with their types and QoS profiles, for
// tools that work with any topic (the CLI's list/echo/hz, the recorder).
// docs/topics.md describes each; topics.hpp has the names for code.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace omnislam::topics {

struct TopicInfo {
  std::string pattern;      ///< topic name; "<i>" stands for a camera index
  std::string type_name;    ///< DDS type name ("omnislam::msg::Image")
  std::string qos_profile;  ///< QoS profile a reader should use to match the writers
};

inline const std::vector<TopicInfo>& known_topics() {
  static const std::vector<TopicInfo> k = {
      {"omnislam/rig/calibration", "omnislam::msg::RigCalibration", "calibration"},
      {"omnislam/cam/<i>/image", "omnislam::msg::Image", "sensor"},
      {"omnislam/lidar/scan", "omnislam::msg::PointCloud", "sensor"},
      {"omnislam/cam/<i>/features", "omnislam::msg::FeatureSet", "state"},
      {"omnislam/cam/<i>/depth", "omnislam::msg::DepthSet", "state"},
      {"omnislam/budget/quota", "omnislam::msg::BudgetQuota", "state"},
      {"omnislam/budget/selected", "omnislam::msg::SelectedFeatures", "state"},
      {"omnislam/optimiser/feedback", "omnislam::msg::TrackingFeedback", "state"},
      {"omnislam/rig/pose", "omnislam::msg::RigPose", "state"},
      {"omnislam/rig/keyframe", "omnislam::msg::Keyframe", "state"},
      {"omnislam/map/points", "omnislam::msg::MapPoints", "state"},
      {"omnislam/health", "omnislam::msg::Health", "health"},
      {"omnislam/replay/ack", "omnislam::msg::FrameAck", "state"},
  };
  return k;
}

/// Does `topic` match `pattern` ("<i>" matches a decimal camera index)?
inline bool topic_matches(std::string_view pattern, std::string_view topic) {
  const auto at = pattern.find("<i>");
  if (at == std::string_view::npos) return pattern == topic;
  const std::string_view head = pattern.substr(0, at), tail = pattern.substr(at + 3);
  if (topic.size() <= head.size() + tail.size()) return false;
  if (topic.substr(0, head.size()) != head || topic.substr(topic.size() - tail.size()) != tail) return false;
  const std::string_view digits = topic.substr(head.size(), topic.size() - head.size() - tail.size());
  for (char c : digits)
    if (c < '0' || c > '9') return false;
  return digits.size() <= 3;
}

inline std::optional<TopicInfo> find_topic(std::string_view topic) {
  for (const auto& t : known_topics())
    if (topic_matches(t.pattern, topic)) return t;
  return std::nullopt;
}

}  // namespace omnislam::topics
