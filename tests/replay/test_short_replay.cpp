// A replay that lasts a moment is still seen whole by a client started with
// it (issue #18): its calibration, image and scan writers, not only its
// Health. CI once saw the security test's plain watcher discover the poses
// and the Health of a 10-frame replay but none of the replayer's writers:
// the replayer deleted them when it ended, before its Health linger
// (common/transport/health.hpp), so only the participant stayed visible.
//
// Each round starts a watcher in this process (discovery polled every 10 ms,
// plus a calibration reader: the subscription of a monitoring client or a
// service that starts beside the replay) and, at the same moment,
// omnislam-sensor-replayer on a 4-frame folder at 50x real time (its 0.15 s
// of data go out in 3 ms: the process would end at once but for the
// linger). Once the replayer has exited, the watcher must have seen a writer
// on the calibration, every image and the scan topic, and hold the
// calibration of the folder's rig.yaml. The control: it saw the replayer's
// Health writer (which lingered before the fix too). Against the old order
// (writers deleted before the linger), Fast DDS failed 6 of 9 rounds.
// Fast DDS and Cyclone; domains 200 (Fast DDS) and 201 (Cyclone), or
// OMNISLAM_DOMAIN_ID and the next one when set (fixtures::test_domain).
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <mutex>
#include <ostream>
#include <set>
#include <string>
#include <thread>

#include "common/camera/rig_io.hpp"
#include "common/core/subprocess.hpp"
#include "common/msg/rig_calibration.hpp"
#include "common/transport/topics.hpp"
#include "common/transport/typed.hpp"
#include "tests/dataset/dataset_fixtures.hpp"
#include "tests/transport/loopback.hpp"

using namespace omnislam;
using namespace std::chrono_literals;

#ifndef OMNISLAM_REPLAYER
#error "OMNISLAM_REPLAYER must name omnislam-sensor-replayer"
#endif

namespace {

constexpr int kRounds = 3;
const std::string kDeploy = OMNISLAM_DEPLOY_DIR;

std::string joined(const std::set<std::string>& s) {
  std::string o;
  for (const auto& t : s) o += t + " ";
  return o;
}

struct Case {
  std::string vendor;
  int domain;  ///< its own; OMNISLAM_DOMAIN_ID + index when set
  int index;
};

std::ostream& operator<<(std::ostream& o, const Case& c) {
  return o << c.vendor << ", domain " << c.domain << " (or OMNISLAM_DOMAIN_ID + " << c.index << ")";
}

class ShortReplay : public ::testing::TestWithParam<Case> {};

TEST_P(ShortReplay, AClientStartedWithItSeesEveryWriterAndGetsTheCalibration) {
  const Case c = GetParam();
  const int domain = fixtures::test_domain(c.domain, c.index);
  omnislam::testing::FolderSpec spec;  // 2 cameras, 4 frames at 20 Hz, 2 scans
  const auto root = std::filesystem::path(::testing::TempDir()) / ("omnislam_short_replay_" + c.vendor);
  omnislam::testing::write_euroc_folder(root, spec);
  auto rig = read_rig_yaml((root / "rig.yaml").string());
  ASSERT_TRUE(rig.ok()) << rig.message();
  std::set<std::string> expected = {topics::kRigCalibration, topics::kLidarScan};
  for (int i = 0; i < spec.cameras; ++i) expected.insert(topics::camera_image(i));

  for (int round = 0; round < kRounds; ++round) {
    SCOPED_TRACE("round " + std::to_string(round));
    const auto spawned = std::chrono::steady_clock::now();
    Child replayer({OMNISLAM_REPLAYER, root.string(), "--speed", "50", "--progress", "0", "--config",
                    kDeploy + "/transport-loopback-" + c.vendor + ".yaml", "--domain", std::to_string(domain)},
                   {}, ::testing::TempDir() + "omnislam_short_replay_" + c.vendor + ".log");
    ASSERT_TRUE(replayer.started()) << replayer.error();
    auto part = transport::create_participant(fixtures::loopback_config(
        c.vendor == "fastdds" ? transport::Backend::FastDds : transport::Backend::Cyclone, domain));
    ASSERT_TRUE(part.ok()) << part.message();
    std::mutex mutex;
    std::set<std::string> seen;  // topics on which a writer was discovered
    std::vector<msg::RigCalibration> calibrations;
    transport::Subscriber<msg::RigCalibration>::Options o;
    o.on_message = [&](msg::RigCalibration&& m) {
      std::lock_guard<std::mutex> lock(mutex);
      calibrations.push_back(std::move(m));
    };
    auto sub = transport::Subscriber<msg::RigCalibration>::create(**part, topics::kRigCalibration, "calibration",
                                                                  std::move(o));
    ASSERT_TRUE(sub.ok()) << sub.message();
    std::atomic<bool> done{false};
    std::thread poller([&] {
      while (!done) {
        for (const auto& t : (*part)->discovered_topics()) {
          std::lock_guard<std::mutex> lock(mutex);
          if (t.writers > 0) seen.insert(t.topic);
        }
        std::this_thread::sleep_for(10ms);
      }
    });
    const int code = replayer.wait(60s);
    const double life_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - spawned).count();
    done = true;
    poller.join();
    ASSERT_EQ(code, 0) << replayer.output();
    // The calibration is reliable and transient local: matched before the
    // writer went away, it is here or being handed to the callback.
    transport::detail::wait_until([&] {
      std::lock_guard<std::mutex> lock(mutex);
      return !calibrations.empty();
    }, 2000ms);
    std::lock_guard<std::mutex> lock(mutex);
    EXPECT_TRUE(seen.count(topics::kHealth)) << "control: the replayer's Health writer was never discovered; saw: "
                                             << joined(seen) << "\n" << replayer.output();
    for (const auto& t : expected)
      EXPECT_TRUE(seen.count(t)) << "no writer discovered on " << t << " while the replayer ran; saw: "
                                 << joined(seen);
    if (calibrations.empty()) {
      ADD_FAILURE() << "a calibration reader started with the replay never received it\n" << replayer.output();
      continue;
    }
    auto got = msg::from_msg(calibrations.back(), topics::kRigCalibration);
    ASSERT_TRUE(got.ok()) << got.message();
    ASSERT_EQ(got->cameras.size(), rig->cameras.size());
    for (std::size_t i = 0; i < rig->cameras.size(); ++i) {
      EXPECT_EQ(got->cameras[i].name, rig->cameras[i].name);
      EXPECT_EQ(got->cameras[i].camera.model().params_vector(), rig->cameras[i].camera.model().params_vector());
    }
    EXPECT_TRUE(got->lidar.has_value());
    std::cout << c.vendor << " round " << round << ": replayer process " << life_ms << " ms\n";
  }
}

INSTANTIATE_TEST_SUITE_P(Vendors, ShortReplay,
                         ::testing::Values(Case{"fastdds", 200, 0}, Case{"cyclone", 201, 1}),
                         [](const ::testing::TestParamInfo<Case>& i) { return i.param.vendor; });

}  // namespace
