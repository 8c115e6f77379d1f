// The service shell helpers: the calibration follower across vendors (late
// joiner, replacement, rejection of an invalid calibration) and the stop flag.
#include <gtest/gtest.h>

#include <chrono>
#include <csignal>

#include "common/camera/default_cameras.hpp"
#include "common/camera/pinhole_radtan.hpp"
#include "common/camera/equisolid.hpp"
#include "common/msg/rig_calibration.hpp"
#include "common/transport/service.hpp"
#include "tests/transport/loopback.hpp"

using namespace omnislam;
using namespace std::chrono_literals;
using transport::Backend;

namespace {

constexpr int kDomain = 42;

std::unique_ptr<transport::Participant> make(Backend b) {
  auto r = transport::create_participant(fixtures::loopback_config(b, kDomain));
  EXPECT_TRUE(r.ok()) << r.message();
  return r.ok() ? std::move(*r) : nullptr;
}

Rig two_camera_rig(double baseline_m) {
  Rig rig;
  RigCamera cam0;
  cam0.name = "cam0";
  cam0.camera = make_default_camera<PinholeRadtan<double>>();
  RigCamera cam1;
  cam1.name = "cam1";
  cam1.camera = make_default_camera<Equisolid<double>>();
  cam1.T_rig_cam.translation() = Eigen::Vector3d(baseline_m, 0, 0);
  rig.cameras.push_back(cam0);
  rig.cameras.push_back(cam1);
  return rig;
}

}  // namespace

TEST(RigFollower, LateJoinerOnTheOtherVendorGetsTheCalibrationAndItsReplacement) {
  auto pub_part = make(Backend::FastDds);
  auto sub_part = make(Backend::Cyclone);
  ASSERT_TRUE(pub_part && sub_part);
  const std::string topic = "omnislam/test/service/calibration_a";
  auto pub = transport::Publisher<msg::RigCalibration>::create(*pub_part, topic, "calibration");
  ASSERT_TRUE(pub.ok()) << pub.message();
  ASSERT_TRUE((*pub)->publish(msg::to_msg(two_camera_rig(0.1), "test-rig", 1'700'000'000'000'000'000)).ok());

  // Created after the calibration was published: transient local delivers it.
  auto follower = transport::RigFollower::create(*sub_part, nullptr, {topic, "calibration"});
  ASSERT_TRUE(follower.ok()) << follower.message();
  auto first = (*follower)->wait(15s);
  ASSERT_TRUE(first.ok()) << first.message();
  EXPECT_EQ((*first)->version, 1u);
  ASSERT_EQ((*first)->rig.cameras.size(), 2u);
  EXPECT_EQ((*first)->rig.cameras[1].name, "cam1");
  EXPECT_NEAR((*first)->rig.cameras[1].T_rig_cam.translation().x(), 0.1, 1e-12);
  EXPECT_EQ((*first)->msg.rig_name(), "test-rig");

  ASSERT_TRUE((*pub)->publish(msg::to_msg(two_camera_rig(0.25), "test-rig", 1'700'000'001'000'000'000)).ok());
  const auto end = std::chrono::steady_clock::now() + 10s;
  while ((*follower)->latest()->version < 2 && std::chrono::steady_clock::now() < end)
    std::this_thread::sleep_for(10ms);
  auto second = (*follower)->latest();
  EXPECT_EQ(second->version, 2u);
  EXPECT_NEAR(second->rig.cameras[1].T_rig_cam.translation().x(), 0.25, 1e-12);
}

TEST(RigFollower, InvalidCalibrationIsReportedToHealthAndTheLastGoodOneKept) {
  auto part = make(Backend::Cyclone);
  ASSERT_TRUE(part);
  const std::string topic = "omnislam/test/service/calibration_b";
  auto health = transport::HealthReporter::create(*part, "test_service",
                                                  {std::chrono::milliseconds(1000), "omnislam/test/service/health"});
  ASSERT_TRUE(health.ok()) << health.message();
  auto follower = transport::RigFollower::create(*part, health->get(), {topic, "calibration"});
  ASSERT_TRUE(follower.ok()) << follower.message();
  auto pub = transport::Publisher<msg::RigCalibration>::create(*part, topic, "calibration");
  ASSERT_TRUE(pub.ok());

  auto good = msg::to_msg(two_camera_rig(0.1), "test-rig", 1);
  ASSERT_TRUE((*pub)->publish(good).ok());
  ASSERT_TRUE((*follower)->wait(10s).ok());

  auto bad = good;
  bad.cameras()[1].params().clear();  // a model without its parameters
  ASSERT_TRUE((*pub)->publish(bad).ok());
  const auto end = std::chrono::steady_clock::now() + 10s;
  while ((*follower)->rejected() == 0 && std::chrono::steady_clock::now() < end)
    std::this_thread::sleep_for(10ms);
  EXPECT_EQ((*follower)->rejected(), 1u);
  EXPECT_EQ((*follower)->latest()->version, 1u);
  const msg::Health h = (*health)->snapshot();
  const std::string last_error = h.last_error().to_string();
  EXPECT_NE(last_error.find(topic), std::string::npos) << last_error;
  EXPECT_NE(last_error.find("cam1"), std::string::npos) << last_error;
}

TEST(RigFollower, WaitWithoutAnyCalibrationTimesOutNamingTheTopic) {
  auto part = make(Backend::FastDds);
  ASSERT_TRUE(part);
  auto follower = transport::RigFollower::create(*part, nullptr, {"omnislam/test/service/nobody", "calibration"});
  ASSERT_TRUE(follower.ok());
  auto r = (*follower)->wait(300ms);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("omnislam/test/service/nobody"), std::string::npos) << r.message();
  EXPECT_EQ((*follower)->latest(), nullptr);
}

TEST(StopFlag, SigtermSetsItAndSleepReturnsEarly) {
  transport::install_stop_handlers();
  EXPECT_FALSE(transport::stop_requested());
  EXPECT_TRUE(transport::sleep_unless_stopped(10ms));
  std::raise(SIGTERM);
  EXPECT_TRUE(transport::stop_requested());
  EXPECT_FALSE(transport::sleep_unless_stopped(10s));
}

TEST(Discovery, EachVendorSeesTheOthersTopicsWithTypeAndEndpointCounts) {
  auto fast = make(Backend::FastDds);
  auto cyc = make(Backend::Cyclone);
  ASSERT_TRUE(fast && cyc);
  auto pose_pub = transport::Publisher<msg::RigPose>::create(*fast, "omnislam/test/discovery/pose", "state");
  auto pose_pub2 = transport::Publisher<msg::RigPose>::create(*fast, "omnislam/test/discovery/pose", "state");
  auto health_sub = transport::Subscriber<msg::Health>::create(*cyc, "omnislam/test/discovery/health", "health");
  ASSERT_TRUE(pose_pub.ok() && pose_pub2.ok() && health_sub.ok());
  auto find = [](const std::vector<transport::DiscoveredTopic>& ts, const std::string& name) {
    for (const auto& t : ts)
      if (t.topic == name) return std::optional<transport::DiscoveredTopic>(t);
    return std::optional<transport::DiscoveredTopic>();
  };
  std::optional<transport::DiscoveredTopic> pose, health;
  const auto end = std::chrono::steady_clock::now() + 15s;
  while (std::chrono::steady_clock::now() < end) {
    pose = find(cyc->discovered_topics(), "omnislam/test/discovery/pose");
    health = find(fast->discovered_topics(), "omnislam/test/discovery/health");
    if (pose && pose->writers == 2 && health && health->readers == 1) break;
    std::this_thread::sleep_for(50ms);
  }
  ASSERT_TRUE(pose && health);
  EXPECT_EQ(pose->type_name, "omnislam::msg::RigPose");
  EXPECT_EQ(pose->writers, 2);
  EXPECT_EQ(pose->readers, 0);
  EXPECT_EQ(health->type_name, "omnislam::msg::Health");
  EXPECT_EQ(health->readers, 1);
  // A participant's own endpoints are not "discovered".
  EXPECT_FALSE(find(fast->discovered_topics(), "omnislam/test/discovery/pose"));
  EXPECT_FALSE(find(cyc->discovered_topics(), "omnislam/test/discovery/health"));
  // Removal is seen too.
  pose_pub2->reset();
  const auto end2 = std::chrono::steady_clock::now() + 15s;
  while (std::chrono::steady_clock::now() < end2) {
    pose = find(cyc->discovered_topics(), "omnislam/test/discovery/pose");
    if (pose && pose->writers == 1) break;
    std::this_thread::sleep_for(50ms);
  }
  ASSERT_TRUE(pose);
  EXPECT_EQ(pose->writers, 1);
}
