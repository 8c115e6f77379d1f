// In-process == DDS: omnislam-tracker in its own process gets the rig
// calibration and a sequence of images in lockstep (each FeatureSet awaited
// before the next image) and must publish exactly the features and ids that
// the in-process Tracker computes from the same messages; a bad image in
// the middle gets an empty FeatureSet and a Health warning, and tracking
// goes on. Both directions across vendors.
#include <chrono>
#include <optional>

#include <gtest/gtest.h>

#include "common/core/subprocess.hpp"
#include "common/msg/rig_calibration.hpp"
#include "common/msg/trace.hpp"
#include "common/transport/topics.hpp"
#include "common/transport/typed.hpp"
#include "services/tracker/feature_msg.hpp"
#include "services/tracker/image_decode.hpp"
#include "tests/tracking/tracking_test_util.hpp"
#include "tests/transport/loopback.hpp"

namespace omnislam::tracking {
namespace {

using namespace std::chrono_literals;
using transport::Backend;

msg::Image make_image(int k, const cv::Mat& img, const std::string& encoding) {
  msg::Image m;
  m.trace().exposure_ns(1'700'000'000'000'000'000 + k * 100'000'000LL);
  m.trace().frame_seq(k);
  msg::add_stage(m.trace(), "test_replayer");
  m.camera_index(0);
  m.camera_name("front");
  m.image_seq(k);
  m.width(img.cols);
  m.height(img.rows);
  m.encoding(encoding);
  if (encoding == "png") {
    std::vector<std::uint8_t> buf;
    cv::imencode(".png", img, buf);
    m.data(std::move(buf));
    m.step(0);
  } else {
    const cv::Mat c = img.isContinuous() ? img : img.clone();
    m.step(static_cast<std::uint32_t>(c.cols * c.elemSize()));
    m.data(std::vector<std::uint8_t>(c.data, c.data + c.total() * c.elemSize()));
  }
  return m;
}

void run(Backend tracker_vendor, Backend test_vendor, int domain) {
  const std::string tag = std::string(transport::to_string(tracker_vendor)) + "_" + std::to_string(domain);
  Child child({OMNISLAM_TRACKER, "--camera", "0", "--config",
               std::string(OMNISLAM_DEPLOY_DIR) + "/transport-loopback-fastdds.yaml", "--dds",
               transport::to_string(tracker_vendor), "--domain", std::to_string(domain),
               "--calibration-timeout", "60"},
              {}, ::testing::TempDir() + "omnislam_tracker_" + tag + ".log");
  ASSERT_TRUE(child.started());

  auto part = transport::create_participant(fixtures::loopback_config(test_vendor, domain));
  ASSERT_TRUE(part) << part.message();
  auto calib = transport::Publisher<msg::RigCalibration>::create(**part, topics::kRigCalibration, "calibration");
  auto images = transport::Publisher<msg::Image>::create(**part, topics::camera_image(0), "sensor");
  auto quota = transport::Publisher<msg::BudgetQuota>::create(**part, topics::kBudgetQuota, "state");
  auto features = transport::Subscriber<msg::FeatureSet>::create(**part, topics::camera_features(0), "state");
  auto health = transport::Subscriber<msg::Health>::create(**part, topics::kHealth, "health");
  ASSERT_TRUE(calib && images && quota && features && health);

  Rig rig;
  rig.cameras.push_back({"front", test::theta_front(), Eigen::Isometry3d::Identity()});
  const msg::RigCalibration calibration = msg::to_msg(rig, "theta_s", 1'700'000'000'000'000'000);
  ASSERT_TRUE((*calib)->publish(calibration));
  // The in-process reference works from the calibration as received.
  auto rig_rx = msg::from_msg(calibration, "test");
  ASSERT_TRUE(rig_rx) << rig_rx.message();
  auto reference = Tracker::create(rig_rx->cameras[0].camera, 0, TrackerConfig{});
  ASSERT_TRUE(reference) << reference.message();

  ASSERT_TRUE((*images)->wait_for_readers(1, 30s)) << child.output();
  ASSERT_TRUE((*features)->wait_for_writers(1, 30s)) << child.output();

  struct Step {
    const char* file;  // nullptr: a black image
    const char* encoding;
    std::optional<std::uint32_t> quota;
  };
  const Step steps[] = {{"front0000.png", "bgr8", {}},  {"front0003.png", "mono8", {}},
                        {nullptr, "mono8", {}},          {"front0006.png", "png", {}},
                        {"front0009.png", "rgb8", {}},   {"front0012.png", "mono8", 60u}};
  int k = 0, bad_seen = 0;
  for (const Step& s : steps) {
    cv::Mat img;
    if (!s.file) {
      img = cv::Mat(640, 640, CV_8UC1, cv::Scalar(0));
    } else {
      img = cv::imread(test::test_data(std::string("theta_s/front/") + s.file),
                       std::string(s.encoding) == "mono8" || std::string(s.encoding) == "png"
                           ? cv::IMREAD_GRAYSCALE : cv::IMREAD_COLOR);
      if (std::string(s.encoding) == "rgb8") cv::cvtColor(img, img, cv::COLOR_BGR2RGB);
    }
    ASSERT_FALSE(img.empty());
    if (s.quota) {
      msg::BudgetQuota q;
      msg::CameraQuota cq;
      cq.camera_index(0);
      cq.quota(*s.quota);
      q.quotas().push_back(cq);
      q.total_budget(*s.quota);
      ASSERT_TRUE((*quota)->wait_for_readers(1, 10s));
      ASSERT_TRUE((*quota)->publish(q));
      ASSERT_TRUE((*quota)->wait_for_acks(10s));
    }
    const msg::Image m = make_image(k, img, s.encoding);
    // Lockstep; the image topic is best effort, so resend (same image_seq:
    // the service answers it once) until the FeatureSet is there.
    std::optional<msg::FeatureSet> got;
    for (int attempt = 0; attempt < 5 && !got; ++attempt) {
      ASSERT_TRUE((*images)->publish(m));
      const auto end = std::chrono::steady_clock::now() + 5s;
      while (!got && std::chrono::steady_clock::now() < end) {
        auto f = (*features)->wait_take(100ms);
        if (f && f->trace().exposure_ns() == m.trace().exposure_ns()) got = std::move(*f);
      }
    }
    ASSERT_TRUE(got) << "no FeatureSet for image " << k << "\n" << child.output();

    // Trace carried over, our stage added.
    ASSERT_EQ(got->trace().stages().size(), 2u);
    EXPECT_EQ(got->trace().stages()[0], m.trace().stages()[0]);
    EXPECT_EQ(got->trace().stages()[1].stage().to_string(), "tracker0");
    EXPECT_EQ(got->trace().frame_seq(), static_cast<std::uint64_t>(k));

    auto gray = tracker_service::decode_gray(m, "test");
    ASSERT_TRUE(gray) << gray.message();
    auto frame = reference->process(*gray, m.trace().exposure_ns(), s.quota);
    if (!frame) {
      ++bad_seen;
      EXPECT_TRUE(got->features().empty()) << "bad image " << k << ": " << frame.message();
    } else {
      const msg::FeatureSet expected = tracker_service::to_msg(*frame, m.trace());
      EXPECT_EQ(got->quota(), expected.quota()) << k;
      EXPECT_EQ(got->num_candidates(), expected.num_candidates()) << k;
      EXPECT_EQ(got->image_width(), 640u);
      ASSERT_EQ(got->features().size(), expected.features().size()) << k;
      EXPECT_GT(got->features().size(), 50u);
      for (std::size_t i = 0; i < expected.features().size(); ++i)
        ASSERT_EQ(got->features()[i], expected.features()[i]) << "image " << k << " feature " << i;
      if (s.quota) {
        EXPECT_EQ(got->features().size(), *s.quota);
      }
      if (k > 0 && k != 3) {
        int tracked = 0;
        for (const auto& f : got->features()) tracked += f.age() > 0;
        EXPECT_GT(tracked, s.quota ? static_cast<int>(*s.quota) / 2 : 50) << k;
      }
    }
    ++k;
  }
  EXPECT_EQ(bad_seen, 1);

  // Health names the bad image and counts it.
  bool warned = false;
  const auto end = std::chrono::steady_clock::now() + 10s;
  while (!warned && std::chrono::steady_clock::now() < end) {
    auto h = (*health)->wait_take(200ms);
    if (!h || h->service().to_string() != "tracker0") continue;
    std::uint64_t bad = 0, out = 0;
    for (const auto& c : h->counters()) {
      if (c.name().to_string() == "bad_images") bad = c.value();
      if (c.name().to_string() == "frames_out") out = c.value();
    }
    warned = bad == 1 && out == 6 && h->last_error().to_string().find("black") != std::string::npos;
  }
  EXPECT_TRUE(warned) << child.output();

  child.terminate();
  EXPECT_EQ(child.wait(20s), 0) << child.output();
}

TEST(TrackerService, FastDdsTrackerMatchesInProcessOverCyclone) {
  OMNISLAM_NEEDS_TEST_DATA();
  run(Backend::FastDds, Backend::Cyclone, 80);
}

TEST(TrackerService, CycloneTrackerMatchesInProcessOverFastDds) {
  OMNISLAM_NEEDS_TEST_DATA();
  run(Backend::Cyclone, Backend::FastDds, 81);
}

}  // namespace
}  // namespace omnislam::tracking
