// The tracker service's helpers: every image encoding it accepts decodes to
// the grey image an independent reference gives (the source pixels, the
// ITU-R BT.601 luma formula, lossless PNG), bad messages are errors that
// name the topic and the problem; FeatureSet conversion keeps every field.
#include <gtest/gtest.h>

#include "common/msg/validate.hpp"
#include "services/tracker/feature_msg.hpp"
#include "services/tracker/image_decode.hpp"
#include "tests/tracking/tracking_test_util.hpp"

namespace omnislam::tracker_service {
namespace {

msg::Image raw(const cv::Mat& img, const std::string& encoding, int pad = 0) {
  msg::Image m;
  m.width(img.cols);
  m.height(img.rows);
  m.encoding(encoding);
  const std::size_t row = img.cols * img.elemSize();
  m.step(static_cast<std::uint32_t>(row + pad));
  for (int y = 0; y < img.rows; ++y) {
    m.data().insert(m.data().end(), img.ptr<std::uint8_t>(y), img.ptr<std::uint8_t>(y) + row);
    m.data().insert(m.data().end(), pad, 0xAB);
  }
  return m;
}

msg::Image compressed(const cv::Mat& img, const std::string& encoding) {
  msg::Image m;
  m.width(img.cols);
  m.height(img.rows);
  m.encoding(encoding);
  std::vector<std::uint8_t> buf;
  cv::imencode(encoding == "png" ? ".png" : ".jpg", img, buf);
  m.data(buf);
  return m;
}

cv::Mat theta_colour() {
  return cv::imread(tracking::test::test_data("theta_s/front/front0000.png"), cv::IMREAD_COLOR);
}

TEST(DecodeGray, Mono8WithRowPaddingIsTheSourcePixels) {
  OMNISLAM_NEEDS_TEST_DATA();
  cv::Mat g;
  cv::cvtColor(theta_colour(), g, cv::COLOR_BGR2GRAY);
  const msg::Image m = raw(g, "mono8", 13);
  auto d = decode_gray(m, "cam/0/image");
  ASSERT_TRUE(d) << d.message();
  EXPECT_EQ(cv::norm(*d, g, cv::NORM_INF), 0.0);
}

TEST(DecodeGray, ColourIsBt601Luma) {
  OMNISLAM_NEEDS_TEST_DATA();
  const cv::Mat bgr = theta_colour();
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  auto from_bgr = decode_gray(raw(bgr, "bgr8"), "t");
  auto from_rgb = decode_gray(raw(rgb, "rgb8", 4), "t");
  ASSERT_TRUE(from_bgr && from_rgb) << from_bgr.message() << from_rgb.message();
  EXPECT_EQ(cv::norm(*from_bgr, *from_rgb, cv::NORM_INF), 0.0);
  for (int y = 0; y < bgr.rows; y += 17)
    for (int x = 0; x < bgr.cols; x += 13) {
      const auto p = bgr.at<cv::Vec3b>(y, x);
      const double luma = 0.299 * p[2] + 0.587 * p[1] + 0.114 * p[0];
      EXPECT_NEAR(from_bgr->at<std::uint8_t>(y, x), luma, 1.0);
    }
}

TEST(DecodeGray, Mono16KeepsTheUpperByte) {
  cv::Mat m16(4, 6, CV_16UC1);
  for (int k = 0; k < 24; ++k) m16.at<std::uint16_t>(k / 6, k % 6) = static_cast<std::uint16_t>(k * 2000);
  auto d = decode_gray(raw(m16, "mono16"), "t");
  ASSERT_TRUE(d) << d.message();
  for (int k = 0; k < 24; ++k) EXPECT_NEAR(d->at<std::uint8_t>(k / 6, k % 6), k * 2000 / 256.0, 0.51);
}

TEST(DecodeGray, PngIsLosslessAndJpegClose) {
  OMNISLAM_NEEDS_TEST_DATA();
  cv::Mat g;
  cv::cvtColor(theta_colour(), g, cv::COLOR_BGR2GRAY);
  auto png = decode_gray(compressed(g, "png"), "t");
  ASSERT_TRUE(png) << png.message();
  EXPECT_EQ(cv::norm(*png, g, cv::NORM_INF), 0.0);
  auto jpg = decode_gray(compressed(g, "jpeg"), "t");
  ASSERT_TRUE(jpg) << jpg.message();
  EXPECT_LT(cv::norm(*jpg, g, cv::NORM_L1) / g.total(), 3.0);
}

TEST(DecodeGray, BadMessagesNameTheTopicAndTheProblem) {
  const cv::Mat g(8, 10, CV_8UC1, cv::Scalar(7));
  auto expect_bad = [](const msg::Image& m, const std::string& needle) {
    auto d = decode_gray(m, "omnislam/cam/0/image");
    ASSERT_FALSE(d) << needle;
    EXPECT_NE(d.message().find("omnislam/cam/0/image"), std::string::npos) << d.message();
    EXPECT_NE(d.message().find(needle), std::string::npos) << d.message();
  };
  msg::Image m = raw(g, "mono8");
  m.encoding("yuv422");
  expect_bad(m, "encoding");
  m = raw(g, "mono8");
  m.step(5);
  expect_bad(m, "step");
  m = raw(g, "mono8");
  m.data().pop_back();
  expect_bad(m, "bytes");
  m = raw(cv::Mat(8, 10, CV_8UC4, cv::Scalar(1, 2, 3, 4)), "rgba8");
  expect_bad(m, "not supported");
  m = raw(g, "mono8");
  m.width(0);
  expect_bad(m, "empty");
  m = compressed(g, "png");
  m.width(11);
  expect_bad(m, "10x8");
  m = compressed(g, "png");
  std::fill(m.data().begin(), m.data().end(), 0x42);
  expect_bad(m, "not a PNG file");  // the header check before the decode (common/dataset: check_image_header)
}

TEST(FeatureMsg, KeepsEveryFieldAndValidates) {
  tracking::TrackerFrame f;
  f.camera_index = 2;
  f.width = 640;
  f.height = 480;
  f.quota = 100;
  f.num_candidates = 250;
  tracking::Feature a;
  a.id = tracking::make_feature_id(2, 77);
  a.u = 10.5f;
  a.v = 20.25f;
  a.bearing_cam = Eigen::Vector3f(0, 0.6f, 0.8f);
  a.age = 3;
  a.score = 41;
  a.has_descriptor = true;
  for (int k = 0; k < 32; ++k) a.descriptor[k] = static_cast<std::uint8_t>(k * 7);
  tracking::Feature b = a;
  b.id = tracking::make_feature_id(2, 78);
  b.has_descriptor = false;
  f.features = {a, b};
  msg::Trace trace;
  trace.exposure_ns(123);
  trace.frame_seq(9);
  const msg::FeatureSet m = to_msg(f, trace);
  EXPECT_TRUE(msg::validate(m, "t"));
  EXPECT_EQ(m.trace(), trace);
  EXPECT_EQ(m.camera_index(), 2u);
  EXPECT_EQ(m.image_width(), 640u);
  EXPECT_EQ(m.image_height(), 480u);
  EXPECT_EQ(m.quota(), 100u);
  EXPECT_EQ(m.num_candidates(), 250u);
  ASSERT_EQ(m.features().size(), 2u);
  const auto& g = m.features()[0];
  EXPECT_EQ(g.id() >> 56, 2u);
  EXPECT_EQ(g.id() & 0xffffff, 77u);
  EXPECT_EQ(g.u(), 10.5f);
  EXPECT_EQ(g.v(), 20.25f);
  EXPECT_EQ(g.bearing_cam()[1], 0.6f);
  EXPECT_EQ(g.age(), 3u);
  EXPECT_EQ(g.score(), 41.0f);
  ASSERT_EQ(g.descriptor().size(), 32u);
  EXPECT_EQ(g.descriptor()[5], 35);
  EXPECT_TRUE(m.features()[1].descriptor().empty());
  const msg::FeatureSet e = empty_feature_set(trace, 2, 640, 480, 100);
  EXPECT_TRUE(e.features().empty());
  EXPECT_EQ(e.trace(), trace);
  EXPECT_EQ(e.image_width(), 640u);
}

}  // namespace
}  // namespace omnislam::tracker_service
