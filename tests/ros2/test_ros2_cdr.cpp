// ROS 2 messages (idl/ros2/, common/msg/ros2.hpp) against byte layouts
// derived by hand from the published .msg definitions and the CDR rules
// (XCDR1 little endian: 4-byte encapsulation header 00 01 00 00, alignment of
// each primitive to its size counted after that header, strings as a uint32
// length that includes the NUL then the bytes and the NUL, sequences as a
// uint32 element count then the elements, fixed arrays without a length).
// Also: DDS type and topic names, stamps, and malformed input.
#include <gtest/gtest.h>

#include <cstring>

#include "common/msg/cdr.hpp"
#include "common/msg/ros2.hpp"

using namespace omnislam;

namespace {

std::vector<std::uint8_t> unhex(std::string h) {
  std::string clean;
  for (char c : h)
    if (c != ' ' && c != '|') clean += c;
  std::vector<std::uint8_t> b;
  for (std::size_t i = 0; i + 1 < clean.size(); i += 2)
    b.push_back(static_cast<std::uint8_t>(std::stoi(clean.substr(i, 2), nullptr, 16)));
  return b;
}

template <class T>
std::vector<std::uint8_t> bytes_of(const T& m) {
  auto b = msg::encode(m);
  EXPECT_TRUE(b.ok()) << b.message();
  return b.ok() ? *b : std::vector<std::uint8_t>{};
}

const char* kOne = "000000000000f03f";    // 1.0 as a little-endian float64
const char* kTwo = "0000000000000040";    // 2.0
const char* kThree = "0000000000000840";  // 3.0
const char* kZero = "0000000000000000";

}  // namespace

TEST(Ros2Cdr, HeaderIsSecNanosecThenFrameIdWithItsNul) {
  const auto h = ros2::make_header(1'000'000'002, "ab");
  //            encap      sec=1      nanosec=2  len=3 (a b NUL)
  EXPECT_EQ(bytes_of(h), unhex("00010000 | 01000000 | 02000000 | 03000000 | 616200"));
  auto back = msg::decode<ros2::Header>(unhex("00010000 01000000 02000000 03000000 616200"));
  ASSERT_TRUE(back.ok()) << back.message();
  EXPECT_EQ(back->frame_id(), "ab");
  EXPECT_EQ(ros2::stamp_ns(back->stamp()), 1'000'000'002);
}

TEST(Ros2Cdr, TransformStampedPadsTheStringsAndAlignsTheDoublesToEight) {
  ros2::TransformStamped t;
  t.header(ros2::make_header(5'000'000'006, "map"));
  t.child_frame_id("x");
  t.transform().translation().x(1.0);
  t.transform().translation().y(2.0);
  t.transform().translation().z(3.0);
  t.transform().rotation(ros2::identity_quaternion());
  // offsets after the header: sec 0, nanosec 4, len 8, "map\0" 12..16,
  // len 16, "x\0" 20..22, 2 pad bytes, translation 24..48, rotation 48..80.
  const std::string expected = std::string("00010000 05000000 06000000 04000000 6d617000 02000000 7800 0000") +
                               kOne + kTwo + kThree + kZero + kZero + kZero + kOne;
  EXPECT_EQ(bytes_of(t), unhex(expected));
  EXPECT_EQ(bytes_of(t).size(), 84u);
}

TEST(Ros2Cdr, PointCloud2FieldsAndFlagsAreLaidOutAsTheMsgSays) {
  ros2::PointCloud2 pc;
  pc.header(ros2::make_header(0, "l"));
  pc.height(1);
  pc.width(2);
  ros2::PointField f;
  f.name("x");
  f.offset(0);
  f.datatype(static_cast<std::uint8_t>(ros2::PointFieldType::FLOAT32));
  f.count(1);
  pc.fields().push_back(f);
  pc.is_bigendian(false);
  pc.point_step(4);
  pc.row_step(8);
  pc.data({1, 2, 3, 4, 5, 6, 7, 8});
  pc.is_dense(true);
  const std::string expected =
      "00010000"
      "00000000 00000000 02000000 6c00 0000"  // header: sec, nanosec, "l\0", pad to 16
      "01000000 02000000"                    // height 1, width 2
      "01000000"                             // 1 field
      "02000000 7800 0000 00000000 07 000000 01000000"  // name "x", offset 0, FLOAT32, pad, count 1
      "00 000000"                            // is_bigendian false, pad to 52
      "04000000 08000000"                    // point_step 4, row_step 8
      "08000000 0102030405060708"            // data: 8 bytes
      "01";                                  // is_dense true
  EXPECT_EQ(bytes_of(pc), unhex(expected));
}

TEST(Ros2Cdr, OdometryHasTwoCovariancesOf36DoublesAfterAlignedStrings) {
  ros2::Odometry o;
  o.header(ros2::make_header(0, "odom"));
  o.child_frame_id("base_link");
  o.pose().pose().orientation(ros2::identity_quaternion());
  o.pose().covariance()[0] = 2.0;
  o.twist().covariance()[35] = 3.0;
  const auto b = bytes_of(o);
  // after the header: "odom\0" ends at 17, len at 20, "base_link\0" 24..34,
  // pad to 40; pose 40..96; covariance 96..384; twist 384..432; covariance
  // 432..720 -> 724 bytes with the encapsulation.
  ASSERT_EQ(b.size(), 724u);
  auto at = [&](std::size_t rel) {
    std::string s;
    static const char* d = "0123456789abcdef";
    for (std::size_t i = 4 + rel; i < 4 + rel + 8; ++i) (s += d[b[i] >> 4]) += d[b[i] & 15];
    return s;
  };
  EXPECT_EQ(at(88), kOne);         // orientation.w
  EXPECT_EQ(at(96), kTwo);         // pose covariance[0]
  EXPECT_EQ(at(432 + 35 * 8), kThree);  // twist covariance[35]
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(&b[4 + 24]), 9), "base_link");
}

TEST(Ros2Cdr, TruncatedOrDamagedBytesGiveAnErrorNamingTheInput) {
  ros2::TFMessage tf;
  ros2::TransformStamped t;
  t.header(ros2::make_header(1, "map"));
  t.child_frame_id("odom");
  tf.transforms().push_back(t);
  auto b = bytes_of(tf);
  for (std::size_t n : {std::size_t{2}, std::size_t{7}, b.size() / 2, b.size() - 1}) {
    auto r = msg::decode<ros2::TFMessage>(std::span(b.data(), n), "rt/tf");
    ASSERT_FALSE(r.ok()) << n;
    EXPECT_NE(r.message().find("rt/tf"), std::string::npos) << r.message();
  }
  auto huge = b;
  huge[4] = 0xe8;  // the sequence length: 1000 transforms in a buffer of one
  huge[5] = 0x03;
  auto r = msg::decode<ros2::TFMessage>(huge, "rt/tf_static");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("rt/tf_static"), std::string::npos) << r.message();
}

TEST(Ros2Names, DdsTypeNamesAreThoseOfTheRmwLayers) {
  EXPECT_STREQ(msg::type_name_v<ros2::Image>, "sensor_msgs::msg::dds_::Image_");
  EXPECT_STREQ(msg::type_name_v<ros2::CompressedImage>, "sensor_msgs::msg::dds_::CompressedImage_");
  EXPECT_STREQ(msg::type_name_v<ros2::CameraInfo>, "sensor_msgs::msg::dds_::CameraInfo_");
  EXPECT_STREQ(msg::type_name_v<ros2::PointCloud2>, "sensor_msgs::msg::dds_::PointCloud2_");
  EXPECT_STREQ(msg::type_name_v<ros2::PoseStamped>, "geometry_msgs::msg::dds_::PoseStamped_");
  EXPECT_STREQ(msg::type_name_v<ros2::PoseWithCovarianceStamped>,
               "geometry_msgs::msg::dds_::PoseWithCovarianceStamped_");
  EXPECT_STREQ(msg::type_name_v<ros2::Odometry>, "nav_msgs::msg::dds_::Odometry_");
  EXPECT_STREQ(msg::type_name_v<ros2::TFMessage>, "tf2_msgs::msg::dds_::TFMessage_");
}

TEST(Ros2Names, TopicNamesGetTheRtPrefixAndBadNamesAreRejected) {
  EXPECT_EQ(*ros2::dds_topic("/tf"), "rt/tf");
  EXPECT_EQ(*ros2::dds_topic("tf_static"), "rt/tf_static");
  EXPECT_EQ(*ros2::dds_topic("/cam0/image_raw/compressed"), "rt/cam0/image_raw/compressed");
  for (const char* bad : {"", "/", "/a//b", "/a/", "~/x", "/{ns}/x", "/a b", "/0cam", "/cam/1x"}) {
    auto r = ros2::dds_topic(bad);
    ASSERT_FALSE(r.ok()) << bad;
    EXPECT_NE(r.message().find(std::string("'") + bad + "'"), std::string::npos) << r.message();
  }
}

TEST(Ros2Time, StampsSplitIntoSecAndNanosecBothWays) {
  for (std::int64_t ns : {std::int64_t{0}, std::int64_t{1}, std::int64_t{999'999'999},
                          std::int64_t{1'700'000'000'123'456'789}, std::int64_t{-1},
                          std::int64_t{-1'500'000'000}}) {
    const auto t = ros2::to_time(ns);
    EXPECT_LT(t.nanosec(), 1'000'000'000u) << ns;
    EXPECT_EQ(ros2::stamp_ns(t), ns);
  }
  EXPECT_EQ(ros2::to_time(-1).sec(), -1);
  EXPECT_EQ(ros2::to_time(-1).nanosec(), 999'999'999u);
  EXPECT_EQ(ros2::to_time(1'700'000'000'123'456'789).sec(), 1'700'000'000);
}

TEST(Ros2PointField, SizesOfTheEightDatatypes) {
  const int expected[] = {0, 1, 1, 2, 2, 4, 4, 4, 8, 0};
  for (int d = 0; d <= 9; ++d) EXPECT_EQ(ros2::point_field_size(static_cast<std::uint8_t>(d)), expected[d]) << d;
}
