// Writes ROS 2 bags (MCAP, profile ros2, ros2msg schemas, CDR) from our ROS 2
// message classes, for the ROS 2 room's tests. The classes' CDR is checked
// byte for byte against Foxglove's serializer (test_ros2_npm).
#pragma once

#include <gtest/gtest.h>

#include <map>
#include <string>

#include "common/mcap/writer.hpp"
#include "common/msg/cdr.hpp"
#include "common/msg/ros2.hpp"

namespace omnislam::testing {

class Ros2BagWriter {
 public:
  explicit Ros2BagWriter(const std::string& path) {
    mcap::WriterOptions o;
    o.profile = "ros2";
    o.library = "omnislam tests";
    auto w = mcap::Writer::open(path, o);
    EXPECT_TRUE(w.ok()) << w.message();
    if (w) w_ = std::move(*w);
  }
  /// Writes `m` on `topic` as ROS 2 type `type` ("sensor_msgs/msg/Image").
  template <class T>
  void write(const std::string& topic, const std::string& type, const T& m, std::uint64_t log_time_ns) {
    if (!w_) return;
    if (!channels_.count(topic)) {
      if (!schemas_.count(type)) {
        const std::string text = "# " + type + " (definition not needed by the reader)\n";
        auto s = w_->add_schema(type, "ros2msg",
                                std::span(reinterpret_cast<const std::uint8_t*>(text.data()), text.size()));
        ASSERT_TRUE(s.ok()) << s.message();
        schemas_[type] = *s;
      }
      auto c = w_->add_channel(schemas_[type], topic, "cdr", {});
      ASSERT_TRUE(c.ok()) << c.message();
      channels_[topic] = *c;
    }
    auto bytes = msg::encode(m);
    ASSERT_TRUE(bytes.ok()) << bytes.message();
    auto st = w_->write_message(channels_[topic], seq_++, log_time_ns, log_time_ns, *bytes);
    ASSERT_TRUE(st.ok()) << st.message();
  }
  void close() {
    if (w_) {
      EXPECT_TRUE(w_->close().ok());
    }
  }

 private:
  std::unique_ptr<mcap::Writer> w_;
  std::map<std::string, std::uint16_t> schemas_, channels_;
  std::uint32_t seq_ = 0;
};

}  // namespace omnislam::testing
