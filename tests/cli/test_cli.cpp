// The CLI client as a separate process on Cyclone DDS against publishers of
// this test on Fast DDS (so every check also crosses vendors): topic list,
// echo (values compared with what was published), hz, status, pose.
#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <thread>

#include "common/core/subprocess.hpp"
#include "common/transport/health.hpp"
#include "common/transport/topic_registry.hpp"
#include "common/transport/topics.hpp"
#include "common/transport/typed.hpp"
#include "tests/transport/loopback.hpp"

using namespace omnislam;
using namespace std::chrono_literals;

namespace {

constexpr int kDomain = 44;

msg::RigPose make_pose(std::uint64_t k) {
  msg::RigPose p;
  p.trace().exposure_ns(1'700'000'000'000'000'000 + static_cast<std::int64_t>(k) * 50'000'000);
  p.trace().frame_seq(k);
  p.T_world_rig().translation().x(1.0 + k);
  p.T_world_rig().translation().y(2.0);
  p.T_world_rig().translation().z(-3.5);
  p.T_world_rig().rotation().w(1.0);
  p.state(msg::TRACKING_METRIC);
  p.num_observations(321);
  p.num_inliers(300);
  p.covariance()[0] = 0.01 * 0.01;
  return p;
}

/// Publishes poses at 20 Hz, Health, and a foreign topic while alive.
class Publishers {
 public:
  Publishers() {
    auto p = transport::create_participant(fixtures::loopback_config(transport::Backend::FastDds, kDomain));
    EXPECT_TRUE(p.ok()) << p.message();
    part_ = std::move(*p);
    pose_ = std::move(transport::Publisher<msg::RigPose>::create(*part_, topics::kRigPose, "state").value());
    foreign_ = std::move(transport::Publisher<msg::Health>::create(*part_, "vendor/other/thing", "state").value());
    health_ = std::move(transport::HealthReporter::create(*part_, "tracker7").value());
    health_->set_state(msg::SERVICE_OK);
    health_->set("frames_in", 1234);
    health_->report_error("omnislam/cam/7/image: 0x0 image");
    thread_ = std::thread([this] {
      std::uint64_t k = 0;
      while (!stop_) {
        (void)pose_->publish(make_pose(k++));
        if (k % 10 == 0) (void)foreign_->publish(msg::Health{});
        std::this_thread::sleep_for(50ms);
      }
    });
  }
  ~Publishers() {
    stop_ = true;
    thread_.join();
  }

 private:
  std::unique_ptr<transport::Participant> part_;
  std::unique_ptr<transport::Publisher<msg::RigPose>> pose_;
  std::unique_ptr<transport::Publisher<msg::Health>> foreign_;
  std::unique_ptr<transport::HealthReporter> health_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

struct Out {
  int code;
  std::string text;
};

Out run_cli(std::vector<std::string> args) {
  static int n = 0;
  const std::string log = (std::filesystem::temp_directory_path() /
                           ("omnislam_test_cli_" + std::to_string(getpid()) + "_" + std::to_string(++n) + ".txt"))
                              .string();
  std::vector<std::string> argv = {OMNISLAM_CLI_EXE};
  argv.insert(argv.end(), args.begin(), args.end());
  for (std::string a : {"--config", OMNISLAM_DEPLOY_DIR "/transport-loopback-cyclone.yaml", "--domain"})
    argv.push_back(a);
  argv.push_back(std::to_string(kDomain));
  Child c(argv, {}, log);
  const int code = c.wait(60s);
  Out o{code, c.output()};
  std::filesystem::remove(log);
  return o;
}

}  // namespace

TEST(Cli, TopicListShowsTypesWritersAndForeignTopics) {
  Publishers pubs;
  Out o = run_cli({"topic", "list", "--wait", "3"});
  EXPECT_EQ(o.code, 0) << o.text;
  EXPECT_NE(o.text.find("omnislam/rig/pose"), std::string::npos) << o.text;
  EXPECT_NE(o.text.find("omnislam::msg::RigPose"), std::string::npos) << o.text;
  EXPECT_NE(o.text.find("omnislam/health"), std::string::npos) << o.text;
  EXPECT_NE(o.text.find("vendor/other/thing"), std::string::npos) << o.text;
  EXPECT_NE(o.text.find("(not an omnislam topic)"), std::string::npos) << o.text;
}

TEST(Cli, EchoPrintsThePublishedValues) {
  Publishers pubs;
  Out o = run_cli({"topic", "echo", "omnislam/rig/pose", "--count", "2", "--timeout", "30"});
  EXPECT_EQ(o.code, 0) << o.text;
  // The values set in make_pose(), printed by the independent formatter path.
  EXPECT_NE(o.text.find(", 2.0000, -3.5000] m"), std::string::npos) << o.text;
  EXPECT_NE(o.text.find("state METRIC  observations 321  inliers 300"), std::string::npos) << o.text;
  EXPECT_NE(o.text.find("sigma rho [0.0100,"), std::string::npos) << o.text;
  std::size_t headers = 0;
  for (std::size_t at = 0; (at = o.text.find("--- omnislam/rig/pose", at)) != std::string::npos; ++at) ++headers;
  EXPECT_EQ(headers, 2u) << o.text;
}

TEST(Cli, EchoOfAnUnknownSilentTopicFailsNamingIt) {
  Out o = run_cli({"topic", "echo", "nobody/publishes/this"});
  EXPECT_EQ(o.code, 1) << o.text;
  EXPECT_NE(o.text.find("nobody/publishes/this"), std::string::npos) << o.text;
  EXPECT_NE(o.text.find("not an omnislam topic"), std::string::npos) << o.text;
}

TEST(Cli, HzMeasuresTheRateOfA20HzPublisher) {
  Publishers pubs;
  Out o = run_cli({"topic", "hz", "omnislam/rig/pose", "--window", "2", "--reports", "3"});
  EXPECT_EQ(o.code, 0) << o.text;
  // Last report (the first ones hold discovery and the writer's history
  // arriving in a burst): the rate of a 50 ms publisher, loosely.
  const auto at = o.text.rfind(": ");
  ASSERT_NE(at, std::string::npos) << o.text;
  const double hz = std::stod(o.text.substr(at + 2));
  EXPECT_GT(hz, 8.0) << o.text;
  EXPECT_LT(hz, 25.0) << o.text;
}

TEST(Cli, StatusShowsEveryServicesHealth) {
  Publishers pubs;
  Out o = run_cli({"status", "--wait", "3"});
  EXPECT_EQ(o.code, 0) << o.text;
  EXPECT_NE(o.text.find("tracker7"), std::string::npos) << o.text;
  EXPECT_NE(o.text.find("DEGRADED"), std::string::npos) << o.text;  // OK + an error reported = degraded
  EXPECT_NE(o.text.find("frames_in=1234"), std::string::npos) << o.text;
  EXPECT_NE(o.text.find("last error: omnislam/cam/7/image: 0x0 image"), std::string::npos) << o.text;
  EXPECT_NE(o.text.find(std::to_string(getpid())), std::string::npos) << o.text;
}

TEST(Cli, PosePrintsOneLinePerPose) {
  Publishers pubs;
  Out o = run_cli({"pose", "--follow", "--count", "3", "--timeout", "30"});
  EXPECT_EQ(o.code, 0) << o.text;
  std::size_t lines = 0;
  for (std::size_t at = 0; (at = o.text.find(" METRIC obs 321 inliers 300\n", at)) != std::string::npos; ++at) ++lines;
  EXPECT_EQ(lines, 3u) << o.text;
}

TEST(Registry, PatternsMatchCameraIndicesOnly) {
  EXPECT_EQ(topics::find_topic("omnislam/cam/12/features")->type_name, "omnislam::msg::FeatureSet");
  EXPECT_EQ(topics::find_topic(topics::camera_image(3))->qos_profile, "sensor");
  EXPECT_FALSE(topics::find_topic("omnislam/cam/x/image"));
  EXPECT_FALSE(topics::find_topic("omnislam/cam//image"));
  EXPECT_FALSE(topics::find_topic("omnislam/rig/pose/extra"));
  // Every registry entry names a type of the contract.
  for (const auto& t : topics::known_topics()) {
    bool found = false;
    std::apply([&](auto... tags) { ((found = found || t.type_name == msg::type_name_v<decltype(tags)>), ...); },
               msg::TopicTypes{});
    EXPECT_TRUE(found) << t.pattern << " " << t.type_name;
  }
}
