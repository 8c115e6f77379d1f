// Semantic validation of received messages: each kind of inconsistency gets
// its own error naming the topic and field; the probe's well-formed samples pass.
#include <gtest/gtest.h>

#include <cmath>

#include "common/msg/cdr.hpp"
#include "common/msg/validate.hpp"
#include "tools/dds-probe/samples.hpp"

using namespace omnislam;

namespace {
void expect_error(const Status& s, const std::string& needle) {
  ASSERT_FALSE(s.ok()) << "expected an error containing '" << needle << "'";
  EXPECT_NE(s.message().find(needle), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("topic/x"), std::string::npos) << s.message();
}
}  // namespace

TEST(Validate, WellFormedSamplesPass) {
  EXPECT_TRUE(msg::validate(fixtures::make_sample<msg::Image>(1, 5000), "topic/x").ok());
  EXPECT_TRUE(msg::validate(fixtures::make_sample<msg::PointCloud>(1, 50), "topic/x").ok());
  EXPECT_TRUE(msg::validate(fixtures::make_sample<msg::RigCalibration>(1, 6), "topic/x").ok());
  EXPECT_TRUE(msg::validate(fixtures::make_sample<msg::RigPose>(1), "topic/x").ok());
  EXPECT_TRUE(msg::validate(fixtures::make_sample<msg::FeatureSet>(1, 20), "topic/x").ok());
  auto depth = fixtures::make_sample<msg::DepthSet>(1, 20);
  for (auto& d : depth.depths()) d.status(msg::DEPTH_OK);
  EXPECT_TRUE(msg::validate(depth, "topic/x").ok());
}

TEST(Validate, ImageSizeMustAgreeWithWidthHeightAndStep) {
  auto img = fixtures::make_sample<msg::Image>(0, 64 * 3 * 10);
  img.data().pop_back();
  expect_error(msg::validate(img, "topic/x"), "needs");
  img = fixtures::make_sample<msg::Image>(0, 64 * 3 * 10);
  img.step(10);
  expect_error(msg::validate(img, "topic/x"), "step 10 is less than width");
  img = fixtures::make_sample<msg::Image>(0, 64 * 3 * 10);
  img.encoding("yuv422_weird");
  expect_error(msg::validate(img, "topic/x"), "unknown encoding");
  img.encoding("rgb8");
  img.width(0);
  expect_error(msg::validate(img, "topic/x"), "empty image");
}

TEST(Validate, PointCloudArraysMustMatchNumPoints) {
  auto pc = fixtures::make_sample<msg::PointCloud>(0, 10);
  pc.xyz().pop_back();
  expect_error(msg::validate(pc, "topic/x"), "xyz has 29 values");
  pc = fixtures::make_sample<msg::PointCloud>(0, 10);
  pc.ring().pop_back();
  expect_error(msg::validate(pc, "topic/x"), "ring has 9 values");
  pc.ring().clear();  // per-point arrays may be absent
  EXPECT_TRUE(msg::validate(pc, "topic/x").ok());
}

TEST(Validate, CalibrationRejectsBadTransformsAndDuplicates) {
  auto cal = fixtures::make_sample<msg::RigCalibration>(0, 3);
  cal.cameras()[1].T_rig_cam().rotation().w(0.9);
  expect_error(msg::validate(cal, "topic/x"), "cameras[1].T_rig_cam: rotation quaternion has norm");
  cal = fixtures::make_sample<msg::RigCalibration>(0, 3);
  cal.cameras()[2].name("cam0");
  expect_error(msg::validate(cal, "topic/x"), "cameras[2].name 'cam0' repeats");
  cal = fixtures::make_sample<msg::RigCalibration>(0, 3);
  cal.cameras()[0].params()[2] = std::nan("");
  expect_error(msg::validate(cal, "topic/x"), "cameras[0].params[2] is not finite");
  cal.cameras().clear();
  expect_error(msg::validate(cal, "topic/x"), "no cameras");
}

TEST(Validate, FeaturesAndDepthsAndPoses) {
  auto fs = fixtures::make_sample<msg::FeatureSet>(0, 5);
  fs.features()[3].bearing_cam({1.0f, 1.0f, 0.0f});
  expect_error(msg::validate(fs, "topic/x"), "features[3].bearing_cam has norm");
  fs = fixtures::make_sample<msg::FeatureSet>(0, 5);
  fs.features()[1].u(std::nanf(""));
  expect_error(msg::validate(fs, "topic/x"), "features[1] pixel is not finite");
  auto ds = fixtures::make_sample<msg::DepthSet>(0, 3);
  ds.depths()[0].status(static_cast<msg::DepthStatus>(77));
  expect_error(msg::validate(ds, "topic/x"), "77 is not a DepthStatus");
  ds = fixtures::make_sample<msg::DepthSet>(0, 3);
  ds.depths()[2].status(msg::DEPTH_OK);
  ds.depths()[2].sigma_m(0.0f);
  expect_error(msg::validate(ds, "topic/x"), "DEPTH_OK needs");
  auto pose = fixtures::make_sample<msg::RigPose>(0);
  pose.T_world_rig().translation().x(INFINITY);
  expect_error(msg::validate(pose, "topic/x"), "translation is not finite");
}

#include "common/msg/trace.hpp"

TEST(Trace, StagesGiveLatenciesFromExposure) {
  msg::Trace t;
  t.exposure_ns(1000);
  EXPECT_TRUE(msg::add_stage(t, "replayer", 1500));
  EXPECT_TRUE(msg::add_stage(t, "tracker0", 4500));
  EXPECT_TRUE(msg::add_stage(t, "optimiser", 9000));
  const auto l = msg::stage_latencies(t);
  ASSERT_EQ(l.size(), 4u);
  EXPECT_EQ(l[0], std::make_pair(std::string("replayer"), TimeNs{500}));
  EXPECT_EQ(l[1], std::make_pair(std::string("tracker0"), TimeNs{3000}));
  EXPECT_EQ(l[2], std::make_pair(std::string("optimiser"), TimeNs{4500}));
  EXPECT_EQ(l[3], std::make_pair(std::string("total"), TimeNs{8000}));
}

TEST(Trace, AFullTraceKeepsTheNewestStage) {
  msg::Trace t;
  for (int i = 0; i < 16; ++i) EXPECT_TRUE(msg::add_stage(t, "s" + std::to_string(i), i));
  EXPECT_FALSE(msg::add_stage(t, "last", 99));
  ASSERT_EQ(t.stages().size(), 16u);
  EXPECT_EQ(t.stages().back().stage().to_string(), "last");
  // Still encodable within the IDL bound.
  EXPECT_TRUE(msg::decode<msg::Trace>(*msg::encode(t)).ok());
}
