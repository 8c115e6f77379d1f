// CDR encode/decode of every contract type: round trips, and rejection of
// truncated, corrupted and foreign bytes (never a crash).
#include <gtest/gtest.h>

#include <random>

#include <fastcdr/Cdr.h>

#include "common/msg/cdr.hpp"
#include "common/msg/messages.hpp"
#include "tools/dds-probe/samples.hpp"

using namespace omnislam;

template <class T>
class CdrTest : public ::testing::Test {};

template <class Tuple>
struct ToTypes;
template <class... Ts>
struct ToTypes<std::tuple<Ts...>> {
  using type = ::testing::Types<Ts...>;
};
using AllTypes = ToTypes<msg::TopicTypes>::type;
TYPED_TEST_SUITE(CdrTest, AllTypes);

TYPED_TEST(CdrTest, RoundTripPreservesEveryField) {
  for (std::uint64_t k : {0ull, 1ull, 17ull}) {
    const TypeParam sent = fixtures::make_sample<TypeParam>(k, 40);
    auto bytes = msg::encode(sent);
    ASSERT_TRUE(bytes.ok()) << bytes.message();
    ASSERT_GE(bytes->size(), 4u);
    EXPECT_EQ((*bytes)[0], 0);
    auto back = msg::decode<TypeParam>(*bytes, "test");
    ASSERT_TRUE(back.ok()) << back.message();
    EXPECT_TRUE(*back == sent);
    // A different sample must not compare equal (the comparison can fail).
    EXPECT_FALSE(*back == fixtures::make_sample<TypeParam>(k + 1, 40));
  }
}

TYPED_TEST(CdrTest, EveryTruncationIsRejectedWithAnError) {
  const TypeParam sent = fixtures::make_sample<TypeParam>(3, 5);
  auto bytes = msg::encode(sent);
  ASSERT_TRUE(bytes.ok());
  // The encoding may end in alignment padding the decoder never reads; every
  // cut before the last field's end must fail.
  const std::size_t full = bytes->size();
  std::size_t accepted_below_full = 0;
  for (std::size_t n = 0; n < full; ++n) {
    std::span<const std::uint8_t> cut(bytes->data(), n);
    auto r = msg::decode<TypeParam>(cut, "omnislam/test");
    if (r.ok()) {
      ++accepted_below_full;
      EXPECT_GE(n + 3, full) << "a cut of " << n << " of " << full << " bytes decoded";
    } else {
      EXPECT_NE(r.message().find("omnislam/test"), std::string::npos) << r.message();
    }
  }
  EXPECT_LE(accepted_below_full, 3u);
}

TYPED_TEST(CdrTest, RandomBytesNeverCrash) {
  std::mt19937 rng(1234);
  const TypeParam sent = fixtures::make_sample<TypeParam>(5, 8);
  auto bytes = msg::encode(sent);
  ASSERT_TRUE(bytes.ok());
  for (int trial = 0; trial < 300; ++trial) {
    std::vector<std::uint8_t> corrupted = *bytes;
    const int flips = 1 + trial % 8;
    for (int f = 0; f < flips; ++f) corrupted[4 + rng() % (corrupted.size() - 4)] = rng();
    auto r = msg::decode<TypeParam>(corrupted, "fuzz");  // ok or error, never a crash
    if (!r.ok()) {
      EXPECT_FALSE(r.message().empty());
    }
  }
}

TEST(Cdr, RejectsForeignEncapsulation) {
  auto bytes = msg::encode(fixtures::make_sample<msg::RigPose>(1));
  ASSERT_TRUE(bytes.ok());
  (*bytes)[1] = 0x07;  // XCDR2 delimited-CDR identifier: not what the contract uses
  auto r = msg::decode<msg::RigPose>(*bytes, "omnislam/rig/pose");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("encapsulation"), std::string::npos) << r.message();
  EXPECT_FALSE(msg::decode<msg::RigPose>(std::span<const std::uint8_t>(bytes->data(), 2)).ok());
}

TEST(Cdr, HugeLengthFieldIsRejectedWithoutAllocating) {
  msg::Image img = fixtures::make_sample<msg::Image>(0, 300);
  auto bytes = msg::encode(img);
  ASSERT_TRUE(bytes.ok());
  // `data` is the last field: its length word sits just before the pixels.
  const std::uint32_t n = static_cast<std::uint32_t>(img.data().size());
  auto it = bytes->end() - n - 4;
  ASSERT_TRUE(std::equal(it, it + 4, reinterpret_cast<const std::uint8_t*>(&n)));
  std::fill(it, it + 4, 0xFF);  // 4 GB - 1 pixels
  auto r = msg::decode<msg::Image>(*bytes, "omnislam/cam/0/image");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("malformed"), std::string::npos) << r.message();
}

TEST(Cdr, DecodesBigEndianFromOtherPlatforms) {
  // An independent encoder: Fast CDR asked for big endian (as a big-endian
  // platform's DDS would send).
  const msg::RigPose pose = fixtures::make_sample<msg::RigPose>(9);
  std::vector<char> buf(msg::RigPose::getCdrSerializedSize(pose) + 4);
  eprosima::fastcdr::FastBuffer fb(buf.data(), buf.size());
  eprosima::fastcdr::Cdr ser(fb, eprosima::fastcdr::Cdr::BIG_ENDIANNESS,
                             eprosima::fastcdr::Cdr::DDS_CDR);
  ser.serialize_encapsulation();
  pose.serialize(ser);
  std::vector<std::uint8_t> bytes(buf.begin(), buf.begin() + ser.getSerializedDataLength());
  EXPECT_EQ(bytes[1], 0x00);  // CDR_BE
  auto r = msg::decode<msg::RigPose>(bytes);
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_TRUE(*r == pose);
}

TEST(Cdr, LayoutMatchesTheIdlByHand) {
  // Hand-computed XCDR1 layout of a Vector3-only message prefix: RigPose
  // starts with Trace { int64 exposure_ns; uint64 frame_seq; sequence stages }.
  msg::RigPose pose;
  pose.trace().exposure_ns(0x0102030405060708ll);
  pose.trace().frame_seq(7);
  auto bytes = msg::encode(pose);
  ASSERT_TRUE(bytes.ok());
  const std::vector<std::uint8_t> expected_prefix = {
      0x00, 0x01, 0x00, 0x00,                          // CDR_LE, options
      0x08, 0x07, 0x06, 0x05, 0x04, 0x03, 0x02, 0x01,  // exposure_ns
      0x07, 0, 0, 0, 0, 0, 0, 0,                       // frame_seq
      0, 0, 0, 0};                                     // stages: length 0
  ASSERT_GE(bytes->size(), expected_prefix.size());
  EXPECT_TRUE(std::equal(expected_prefix.begin(), expected_prefix.end(), bytes->begin()));
}
