// In-process == over DDS: omnislam-depth-registration runs as a separate
// process (Fast DDS or Cyclone DDS); this test publishes the calibration, a
// scan and two FeatureSets (Fast DDS) and checks that the DepthSets it gets
// back equal, field by field and bit for bit, what DepthNode computes here
// from the same messages; a FeatureSet with a camera index the rig does not
// have must give a Health warning and no DepthSet. Domains 100-101, or
// OMNISLAM_DOMAIN_ID and the one after it when that is set
// (fixtures::test_domain).
#include <gtest/gtest.h>

#include <chrono>
#include <cstring>
#include <optional>

#include "common/core/subprocess.hpp"
#include "common/transport/participant.hpp"
#include "common/transport/topics.hpp"
#include "common/transport/typed.hpp"
#include "tests/depth/service_fixture.hpp"
#include "tests/transport/loopback.hpp"

namespace omnislam::depth {
namespace {

using namespace std::chrono_literals;
using transport::Publisher;
using transport::Subscriber;

const std::string kService = OMNISLAM_DEPTH_SERVICE;
const std::string kConfig = std::string(OMNISLAM_DEPLOY_DIR) + "/transport-loopback-fastdds.yaml";

std::uint64_t counter(const msg::Health& h, const std::string& name) {
  for (const auto& c : h.counters())
    if (c.name().to_string() == name) return c.value();
  return 0;
}

template <class T>
auto must(Result<T> r) {
  EXPECT_TRUE(r.ok()) << r.message();
  return std::move(*r);
}

bool same_bits(float a, float b) { return std::memcmp(&a, &b, sizeof a) == 0; }

void expect_equal(const msg::DepthSet& dds, const msg::DepthSet& local) {
  EXPECT_EQ(dds.camera_index(), local.camera_index());
  EXPECT_EQ(dds.scan_stamp_ns(), local.scan_stamp_ns());
  EXPECT_EQ(dds.trace().exposure_ns(), local.trace().exposure_ns());
  EXPECT_EQ(dds.trace().frame_seq(), local.trace().frame_seq());
  ASSERT_EQ(dds.trace().stages().size(), local.trace().stages().size());
  for (std::size_t i = 0; i < dds.trace().stages().size(); ++i)  // stamps are wall clock: names only
    EXPECT_EQ(dds.trace().stages()[i].stage().to_string(), local.trace().stages()[i].stage().to_string());
  ASSERT_EQ(dds.depths().size(), local.depths().size());
  int ok = 0, diff = 0;
  for (std::size_t i = 0; i < dds.depths().size(); ++i) {
    const auto& a = dds.depths()[i];
    const auto& b = local.depths()[i];
    const bool same = a.feature_id() == b.feature_id() && a.status() == b.status() && a.support() == b.support() &&
                      same_bits(a.range_m(), b.range_m()) && same_bits(a.sigma_m(), b.sigma_m());
    if (!same && diff++ < 5)
      ADD_FAILURE() << "camera " << dds.camera_index() << " depth " << i << ": dds (" << a.range_m() << ", "
                    << a.sigma_m() << ", " << a.status() << ", " << a.support() << ") local (" << b.range_m() << ", "
                    << b.sigma_m() << ", " << b.status() << ", " << b.support() << ")";
    ok += a.status() == msg::DEPTH_OK;
  }
  EXPECT_EQ(diff, 0);
  EXPECT_GT(ok, 50);  // the comparison is not between two empty answers
}

void run(const std::string& service_vendor, int domain) {
  const testing::Frame frame = testing::make_frame();
  // In-process reference, from the Rig the service also rebuilds from the message.
  testing::RecordingSink rec;
  DepthNode local(DepthNode::Options{}, rec.sink());
  ASSERT_TRUE(local.set_rig(must(msg::from_msg(frame.calibration, "calibration"))).ok());
  local.on_scan(frame.scan);
  std::vector<msg::DepthSet> expected;
  for (const auto& fs : frame.feature_sets) {
    auto out = local.on_features(fs, 0);
    ASSERT_EQ(out.size(), 1u);
    expected.push_back(out[0]);
  }

  Child service({kService, "--config", kConfig, "--dds", service_vendor, "--domain", std::to_string(domain),
                 "--calibration-timeout-s", "60"},
                {}, ::testing::TempDir() + "omnislam_depth_service_" + service_vendor + ".log");
  ASSERT_TRUE(service.started());

  auto part = must(transport::create_participant(fixtures::loopback_config(transport::Backend::FastDds, domain)));
  auto calib_pub = must(Publisher<msg::RigCalibration>::create(*part, topics::kRigCalibration, "calibration"));
  auto scan_pub = must(Publisher<msg::PointCloud>::create(*part, topics::kLidarScan, "sensor"));
  std::vector<std::unique_ptr<Publisher<msg::FeatureSet>>> feature_pubs;
  std::vector<std::unique_ptr<Subscriber<msg::DepthSet>>> depth_subs;
  for (int c = 0; c < 2; ++c) {
    feature_pubs.push_back(must(Publisher<msg::FeatureSet>::create(*part, topics::camera_features(c), "state")));
    depth_subs.push_back(must(Subscriber<msg::DepthSet>::create(*part, topics::camera_depth(c), "state")));
  }
  auto health_sub = must(Subscriber<msg::Health>::create(*part, topics::kHealth, "health"));
  ASSERT_TRUE(calib_pub->publish(frame.calibration).ok());
  // The service subscribes to the scan and the features once it has the calibration.
  ASSERT_TRUE(scan_pub->wait_for_readers(1, 60s)) << service.output();
  for (auto& p : feature_pubs) ASSERT_TRUE(p->wait_for_readers(1, 30s)) << service.output();
  for (auto& s : depth_subs) ASSERT_TRUE(s->wait_for_writers(1, 30s)) << service.output();

  // The scan is best effort: send until Health counts it.
  std::optional<msg::Health> last;
  auto wait_health = [&](auto done, std::chrono::seconds timeout, auto on_retry) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      if (auto h = health_sub->wait_take(500ms)) {
        if (h->service().to_string() != "depth_registration") continue;
        last = *h;
        if (done(*h)) return true;
      }
      on_retry();
    }
    return false;
  };
  ASSERT_TRUE(scan_pub->publish(frame.scan).ok());
  ASSERT_TRUE(wait_health([](const msg::Health& h) { return counter(h, "scans_in") >= 1; }, 30s,
                          [&] { (void)scan_pub->publish(frame.scan); }))
      << service.output();

  for (int c = 0; c < 2; ++c) ASSERT_TRUE(feature_pubs[c]->publish(frame.feature_sets[c]).ok());
  msg::FeatureSet unknown = frame.feature_sets[0];
  unknown.camera_index(5);  // on camera 0's topic, naming a camera the rig has not
  ASSERT_TRUE(feature_pubs[0]->publish(unknown).ok());

  for (int c = 0; c < 2; ++c) {
    auto got = depth_subs[c]->wait_take(30s);
    ASSERT_TRUE(got) << "no DepthSet on " << topics::camera_depth(c) << "\n" << service.output();
    expect_equal(*got, expected[c]);
  }
  ASSERT_TRUE(wait_health([](const msg::Health& h) { return counter(h, "unknown_camera") >= 1; }, 30s, [] {}))
      << service.output();
  EXPECT_EQ(counter(*last, "depth_sets_out"), 2u);
  EXPECT_EQ(counter(*last, "feature_sets_in"), 3u);
  EXPECT_NE(last->last_error().to_string().find("camera_index 5"), std::string::npos) << last->last_error().to_string();
  EXPECT_EQ(last->state(), msg::SERVICE_DEGRADED);
  EXPECT_FALSE(depth_subs[0]->wait_take(300ms)) << "a DepthSet for the unknown camera";

  service.terminate();
  EXPECT_EQ(service.wait(20s), 0) << service.output();
}

TEST(DepthService, FastDdsServiceEqualsInProcess) { run("fastdds", fixtures::test_domain(100, 0)); }
TEST(DepthService, CycloneServiceEqualsInProcessAcrossVendors) { run("cyclone", fixtures::test_domain(101, 1)); }

}  // namespace
}  // namespace omnislam::depth
