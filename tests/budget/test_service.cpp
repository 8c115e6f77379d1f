// In-process == over DDS: omnislam-budget-manager runs as its own process
// (Fast DDS, or Cyclone DDS across vendors); this test publishes a
// calibration (3 cameras + LiDAR), four frames of FeatureSets and DepthSets
// and the optimiser's feedback after each frame, and checks that the
// BudgetQuota and SelectedFeatures it gets back equal field by field what
// BudgetNode computes here from the same messages (stage stamps aside). The
// service runs with --feedback-wait-ms so that frame k+1 is selected after
// the feedback on frame k, as in-process. A FeatureSet naming a camera the
// rig has not must give a Health warning and no output. Domains 110-111.
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>

#include "common/core/subprocess.hpp"
#include "common/msg/rig_calibration.hpp"
#include "common/transport/participant.hpp"
#include "common/transport/topics.hpp"
#include "common/transport/typed.hpp"
#include "tests/budget/node_fixture.hpp"
#include "tests/transport/loopback.hpp"

namespace omnislam::budget {
namespace {

using namespace std::chrono_literals;
using transport::Publisher;
using transport::Subscriber;

const std::string kService = OMNISLAM_BUDGET_SERVICE;
const std::string kConfig = std::string(OMNISLAM_DEPLOY_DIR) + "/transport-loopback-fastdds.yaml";
constexpr double kHalfFov = 65 * M_PI / 180;
constexpr int kCameras = 3;
constexpr int kFrames = 4;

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

template <class M>
M without_stamps(M m) {
  for (auto& s : m.trace().stages()) s.stamp_ns(0);
  return m;
}

msg::TrackingFeedback feedback_for(const msg::SelectedFeatures& s) {
  msg::TrackingFeedback fb;
  fb.trace(s.trace());
  std::map<std::uint32_t, std::pair<std::uint32_t, std::uint32_t>> per;
  int i = 0;
  for (const auto& ob : s.observations()) {
    const bool in = (i++ % 5) != 0;
    (in ? fb.inlier_ids() : fb.outlier_ids()).push_back(ob.feature_id());
    (in ? per[ob.camera_index()].first : per[ob.camera_index()].second)++;
  }
  for (const auto& [c, io] : per) {
    msg::CameraResidual r;
    r.camera_index(c);
    r.inliers(io.first);
    r.outliers(c == 1 ? io.second * 20 : io.second);  // camera 1 looks bad: its share must drop
    fb.cameras().push_back(r);
  }
  return fb;
}

void run(const std::string& vendor, int domain) {
  using namespace testing;
  const Rig rig = make_rig(kCameras);
  const auto pts = scene(3000, 5);
  const auto T = ring_rig(kCameras);
  std::vector<std::vector<msg::FeatureSet>> fs(kFrames);
  std::vector<std::vector<msg::DepthSet>> ds(kFrames);
  for (int k = 0; k < kFrames; ++k)
    for (int c = 0; c < kCameras; ++c) {
      const CameraCandidates cc = observe(pts, T[c], c, kHalfFov, static_cast<std::uint32_t>(k), 300 + 50 * c);
      fs[k].push_back(feature_set(cc, c, kT0 + k * kFrameNs, static_cast<std::uint32_t>(k)));
      ds[k].push_back(depth_set(cc, c, kT0 + k * kFrameNs, static_cast<std::uint32_t>(k)));
    }
  const std::string budget_file = ::testing::TempDir() + "omnislam_budget_service_" + vendor + ".yaml";
  {
    std::ofstream f(budget_file);
    f << "budget:\n  total_budget: 400\n  min_quota: 30\n";
  }

  // In-process reference, with the Rig the service rebuilds from the message.
  const msg::RigCalibration calibration = msg::to_msg(rig, "budget_test_rig", kT0);
  RecordingSink rec;
  BudgetNode::Options o;
  o.budget = must(BudgetConfig::from_yaml_file(budget_file));
  o.feedback_wait_ns = 20'000'000'000;
  BudgetNode local(o, rec.sink());
  ASSERT_TRUE(local.set_rig(must(msg::from_msg(calibration, "calibration"))).ok());
  std::vector<BudgetOutput> expected;
  for (int k = 0; k < kFrames; ++k) {
    std::vector<BudgetOutput> out;
    for (int c = 0; c < kCameras; ++c) {
      for (auto& x : local.on_features(fs[k][c], 0)) out.push_back(x);
      for (auto& x : local.on_depth(ds[k][c], 0)) out.push_back(x);
    }
    ASSERT_EQ(out.size(), 1u) << k;
    expected.push_back(out[0]);
    local.on_feedback(feedback_for(out[0].selected));
  }
  // The feedback mattered: camera 1's quota fell over the frames.
  EXPECT_LT(expected.back().quota.quotas()[1].quota(), expected.front().quota.quotas()[1].quota());

  Child service({kService, "--config", kConfig, "--budget-config", budget_file, "--dds", vendor, "--domain",
                 std::to_string(domain), "--calibration-timeout-s", "60", "--feedback-wait-ms", "20000"},
                {}, ::testing::TempDir() + "omnislam_budget_service_" + vendor + ".log");
  ASSERT_TRUE(service.started());
  auto part = must(transport::create_participant(fixtures::loopback_config(transport::Backend::FastDds, domain)));
  auto calib_pub = must(Publisher<msg::RigCalibration>::create(*part, topics::kRigCalibration, "calibration"));
  auto feedback_pub = must(Publisher<msg::TrackingFeedback>::create(*part, topics::kTrackingFeedback, "state"));
  std::vector<std::unique_ptr<Publisher<msg::FeatureSet>>> fpubs;
  std::vector<std::unique_ptr<Publisher<msg::DepthSet>>> dpubs;
  for (int c = 0; c < kCameras; ++c) {
    fpubs.push_back(must(Publisher<msg::FeatureSet>::create(*part, topics::camera_features(c), "state")));
    dpubs.push_back(must(Publisher<msg::DepthSet>::create(*part, topics::camera_depth(c), "state")));
  }
  auto quota_sub = must(Subscriber<msg::BudgetQuota>::create(*part, topics::kBudgetQuota, "state"));
  auto selected_sub = must(Subscriber<msg::SelectedFeatures>::create(*part, topics::kSelectedFeatures, "state"));
  auto health_sub = must(Subscriber<msg::Health>::create(*part, topics::kHealth, "health"));
  ASSERT_TRUE(calib_pub->publish(calibration).ok());
  for (auto& p : fpubs) ASSERT_TRUE(p->wait_for_readers(1, 60s)) << service.output();
  for (auto& p : dpubs) ASSERT_TRUE(p->wait_for_readers(1, 30s)) << service.output();
  ASSERT_TRUE(feedback_pub->wait_for_readers(1, 30s)) << service.output();
  ASSERT_TRUE(quota_sub->wait_for_writers(1, 30s)) << service.output();
  ASSERT_TRUE(selected_sub->wait_for_writers(1, 30s)) << service.output();

  for (int k = 0; k < kFrames; ++k) {
    for (int c = 0; c < kCameras; ++c) {
      ASSERT_TRUE(fpubs[c]->publish(fs[k][c]).ok());
      ASSERT_TRUE(dpubs[c]->publish(ds[k][c]).ok());
    }
    auto q = quota_sub->wait_take(30s);
    ASSERT_TRUE(q) << "no BudgetQuota for frame " << k << "\n" << service.output();
    auto s = selected_sub->wait_take(30s);
    ASSERT_TRUE(s) << "no SelectedFeatures for frame " << k << "\n" << service.output();
    EXPECT_TRUE(without_stamps(*q) == without_stamps(expected[k].quota)) << "BudgetQuota of frame " << k << " differs";
    EXPECT_TRUE(without_stamps(*s) == without_stamps(expected[k].selected))
        << "SelectedFeatures of frame " << k << " differs: " << s->observations().size() << " vs "
        << expected[k].selected.observations().size() << " observations";
    ASSERT_EQ(s->trace().stages().size(), expected[k].selected.trace().stages().size());
    EXPECT_EQ(s->trace().stages().back().stage().to_string(), "budget");
    ASSERT_TRUE(feedback_pub->publish(feedback_for(*s)).ok());
  }

  // Bad input: a camera the rig has not, on camera 0's topic.
  msg::FeatureSet unknown = fs[0][0];
  unknown.camera_index(9);
  unknown.trace().exposure_ns(kT0 + 10 * kFrameNs);
  ASSERT_TRUE(fpubs[0]->publish(unknown).ok());
  std::optional<msg::Health> last;
  const auto end = std::chrono::steady_clock::now() + 30s;
  while (std::chrono::steady_clock::now() < end) {
    if (auto h = health_sub->wait_take(500ms)) {
      if (h->service().to_string() != "budget_manager") continue;
      last = *h;
      if (counter(*h, "unknown_camera") >= 1) break;
    }
  }
  ASSERT_TRUE(last) << service.output();
  EXPECT_EQ(counter(*last, "unknown_camera"), 1u) << service.output();
  EXPECT_EQ(counter(*last, "frames_out"), static_cast<std::uint64_t>(kFrames));
  EXPECT_EQ(counter(*last, "feedback_in"), static_cast<std::uint64_t>(kFrames));
  EXPECT_NE(last->last_error().to_string().find("camera_index 9"), std::string::npos) << last->last_error().to_string();
  EXPECT_EQ(last->state(), msg::SERVICE_DEGRADED);
  EXPECT_FALSE(selected_sub->wait_take(300ms)) << "an output for the unknown camera";

  service.terminate();
  EXPECT_EQ(service.wait(20s), 0) << service.output();
}

TEST(BudgetService, FastDdsServiceEqualsInProcess) { run("fastdds", 110); }
TEST(BudgetService, CycloneServiceEqualsInProcessAcrossVendors) { run("cyclone", 111); }

}  // namespace
}  // namespace omnislam::budget
