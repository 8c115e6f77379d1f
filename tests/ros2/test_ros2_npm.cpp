// Our ROS 2 CDR against an independent implementation: Foxglove's ROS 2
// serializer (@foxglove/rosmsg2-serialization, run by node on
// tests/ros2/cdr_reference/encode.js) writes sample messages of every ROS 2
// type we speak from the ROS 2 Humble definitions that
// @foxglove/rosmsg-msgs-common ships. For each sample, our generated class
// (idl/ros2/) must decode the bytes to the same values, field for field, and
// encode them back to the same bytes, byte for byte.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <functional>
#include <map>
#include <set>

#include "common/core/subprocess.hpp"
#include "common/msg/cdr.hpp"
#include "tests/ros2/ros2_json.hpp"

using namespace omnislam;
using nlohmann::json;

namespace {

std::vector<std::uint8_t> unhex(const std::string& h) {
  std::vector<std::uint8_t> b;
  for (std::size_t i = 0; i + 1 < h.size(); i += 2) b.push_back(static_cast<std::uint8_t>(std::stoi(h.substr(i, 2), nullptr, 16)));
  return b;
}
std::string hex(const std::vector<std::uint8_t>& b) {
  static const char* d = "0123456789abcdef";
  std::string s;
  for (auto v : b) {
    s += d[v >> 4];
    s += d[v & 15];
  }
  return s;
}

json reference_samples() {
  const std::string node = OMNISLAM_NODE;
  if (node.find("NOTFOUND") != std::string::npos || !std::filesystem::exists(node)) {
    ADD_FAILURE() << "node (Node.js) not found: install nodejs and npm (tools/setup-deps)";
    return json::array();
  }
  const std::string log = (std::filesystem::path(::testing::TempDir()) / "ros2_cdr_reference.json").string();
  Child c({node, OMNISLAM_ROS2_CDR_REFERENCE}, {}, log);
  const int rc = c.wait(std::chrono::seconds(60));
  EXPECT_EQ(rc, 0) << c.output();
  if (rc != 0) return json::array();
  return json::parse(c.output());
}

// Decodes the reference bytes with our class of `type`: values as JSON and
// our own encoding of the decoded message.
struct Ours {
  std::string error;
  json values;
  std::vector<std::uint8_t> reencoded;
};
template <class T>
Ours run(const std::vector<std::uint8_t>& cdr, const std::string& what) {
  Ours o;
  auto m = msg::decode<T>(cdr, what);
  if (!m) {
    o.error = m.message();
    return o;
  }
  o.values = omnislam::testing::ros2json::j(*m);
  auto b = msg::encode(*m);
  if (!b) o.error = b.message();
  else o.reencoded = *b;
  return o;
}

const std::map<std::string, std::function<Ours(const std::vector<std::uint8_t>&, const std::string&)>> kTypes = {
    {"sensor_msgs/Image", run<ros2::Image>},
    {"sensor_msgs/CompressedImage", run<ros2::CompressedImage>},
    {"sensor_msgs/CameraInfo", run<ros2::CameraInfo>},
    {"sensor_msgs/PointCloud2", run<ros2::PointCloud2>},
    {"geometry_msgs/PoseStamped", run<ros2::PoseStamped>},
    {"geometry_msgs/PoseWithCovarianceStamped", run<ros2::PoseWithCovarianceStamped>},
    {"geometry_msgs/TransformStamped", run<ros2::TransformStamped>},
    {"nav_msgs/Odometry", run<ros2::Odometry>},
    {"tf2_msgs/TFMessage", run<ros2::TFMessage>},
};

}  // namespace

TEST(Ros2CdrReference, EveryTypeDecodesToTheSameValuesAndEncodesToTheSameBytes) {
  const json samples = reference_samples();
  ASSERT_TRUE(samples.is_array());
  std::set<std::string> covered;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const auto& s = samples[i];
    const std::string type = s.at("type");
    const std::string what = "reference sample " + std::to_string(i) + " (" + type + ")";
    auto it = kTypes.find(type);
    ASSERT_NE(it, kTypes.end()) << what << ": no class of ours for this type";
    const auto cdr = unhex(s.at("cdr"));
    const Ours o = it->second(cdr, what);
    ASSERT_EQ(o.error, "") << what;
    EXPECT_EQ(o.values, s.at("message")) << what << "\n ours:      " << o.values.dump()
                                         << "\n reference: " << s.at("message").dump();
    EXPECT_EQ(hex(o.reencoded), hex(cdr)) << what << ": our encoding differs ("
                                          << o.reencoded.size() << " vs " << cdr.size() << " bytes)";
    covered.insert(type);
  }
  // Every type of ours was compared (the reference script names them all).
  EXPECT_EQ(covered.size(), kTypes.size());
  EXPECT_EQ(covered.size(), std::tuple_size_v<msg::Ros2TopicTypes>);
}
