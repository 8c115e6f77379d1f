// The ROS 2 types across DDS vendors, on ROS 2 topic names (rt/...) and type
// names: a Fast DDS writer and a Cyclone DDS reader (and the reverse), UDP on
// loopback, in one process. Each sample must arrive equal to what was sent.
// Domain: 200, or OMNISLAM_DOMAIN_ID when set (tests/transport/loopback.hpp).
#include <gtest/gtest.h>

#include <chrono>

#include "common/transport/participant.hpp"
#include "common/transport/typed.hpp"
#include "tests/ros2/ros2_samples.hpp"
#include "tests/transport/loopback.hpp"

using namespace omnislam;
using namespace std::chrono_literals;
using transport::Backend;

namespace {

struct Participants {
  std::unique_ptr<transport::Participant> fast, cyclone;
};
Participants& participants() {
  static Participants p = [] {
    Participants x;
    auto make = [](Backend b) {
      auto r = transport::create_participant(fixtures::loopback_config(b, fixtures::test_domain(200)));
      if (!r) {
        ADD_FAILURE() << r.message();
        std::abort();
      }
      return std::move(*r);
    };
    x.fast = make(Backend::FastDds);
    x.cyclone = make(Backend::Cyclone);
    return x;
  }();
  return p;
}

int topic_counter = 0;

template <class T>
void round_trip(transport::Participant& from, transport::Participant& to) {
  SCOPED_TRACE(msg::type_name_v<T>);
  auto topic = ros2::dds_topic("/omnislam_test/ros2_" + std::to_string(++topic_counter));
  ASSERT_TRUE(topic.ok()) << topic.message();
  typename transport::Subscriber<T>::Options opts;
  opts.queue_capacity = 64;
  auto sub = transport::Subscriber<T>::create(to, *topic, "state", opts);
  ASSERT_TRUE(sub.ok()) << sub.message();
  auto pub = transport::Publisher<T>::create(from, *topic, "state");
  ASSERT_TRUE(pub.ok()) << pub.message();
  ASSERT_TRUE((*pub)->wait_for_readers(1, 10s)) << "no reader matched";
  ASSERT_TRUE((*sub)->wait_for_writers(1, 10s)) << "no writer matched";
  // Repeat a probe until one arrives (a volatile reader may skip samples
  // written before it placed the writer's first heartbeat), then drain.
  const T probe = omnislam::testing::make_ros2_sample<T>(99);
  bool warmed = false;
  for (int i = 0; i < 150 && !warmed; ++i) {
    ASSERT_TRUE((*pub)->publish(probe).ok());
    if (auto got = (*sub)->wait_take(100ms)) {
      EXPECT_TRUE(*got == probe);
      warmed = true;
    }
  }
  ASSERT_TRUE(warmed) << "no probe arrived in 15 s";
  while ((*sub)->wait_take(200ms)) {}
  for (int k = 0; k < 3; ++k) ASSERT_TRUE((*pub)->publish(omnislam::testing::make_ros2_sample<T>(k)).ok());
  for (int k = 0; k < 3; ++k) {
    auto got = (*sub)->wait_take(10s);
    ASSERT_TRUE(got.has_value()) << "sample " << k << " not received";
    EXPECT_TRUE(*got == omnislam::testing::make_ros2_sample<T>(k)) << "sample " << k << " differs";
  }
  EXPECT_EQ((*sub)->counters().decode_errors, 0u) << (*sub)->last_error();
}

template <std::size_t... I>
void all_types(transport::Participant& from, transport::Participant& to, std::index_sequence<I...>) {
  (round_trip<std::tuple_element_t<I, msg::Ros2TopicTypes>>(from, to), ...);
}
constexpr auto kAll = std::make_index_sequence<std::tuple_size_v<msg::Ros2TopicTypes>>{};

}  // namespace

TEST(Ros2Dds, EveryRos2TypeFromFastDdsToCyclone) {
  all_types(*participants().fast, *participants().cyclone, kAll);
}

TEST(Ros2Dds, EveryRos2TypeFromCycloneToFastDds) {
  all_types(*participants().cyclone, *participants().fast, kAll);
}

TEST(Ros2Dds, TheWireCarriesRos2TypeAndTopicNames) {
  // What a ROS 2 node's discovery sees: our writer's topic and type names.
  auto pub = transport::Publisher<ros2::Odometry>::create(*participants().fast, "rt/omnislam_test/odom", "state");
  ASSERT_TRUE(pub.ok()) << pub.message();
  bool seen = false;
  for (int i = 0; i < 100 && !seen; ++i) {
    for (const auto& t : participants().cyclone->discovered_topics())
      if (t.topic == "rt/omnislam_test/odom" && t.type_name == "nav_msgs::msg::dds_::Odometry_" && t.writers == 1)
        seen = true;
    if (!seen) std::this_thread::sleep_for(100ms);
  }
  EXPECT_TRUE(seen) << "Cyclone did not discover rt/omnislam_test/odom as nav_msgs::msg::dds_::Odometry_";
}
