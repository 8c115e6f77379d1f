// ROS 2 sensor messages -> our events and messages (common/dataset/ros2_convert,
// services/ros2_bridge/ros2_input): PointCloud2 of any field layout against
// points written here at known offsets (row padding, float64, uint8 / uint16
// fields, three point-time conventions), images, and bad input named.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "common/camera/default_cameras.hpp"
#include "common/camera/pinhole_radtan.hpp"
#include "common/dataset/ros2_convert.hpp"
#include "services/ros2_bridge/ros2_input.hpp"

using namespace omnislam;

namespace {

constexpr std::int64_t kStamp = 1'700'000'000'000'000'000;

ros2::PointField field(const std::string& name, std::uint32_t offset, ros2::PointFieldType t) {
  ros2::PointField f;
  f.name(name);
  f.offset(offset);
  f.datatype(static_cast<std::uint8_t>(t));
  f.count(1);
  return f;
}

template <class T>
void put(std::vector<std::uint8_t>& d, std::size_t at, T v) {
  std::memcpy(d.data() + at, &v, sizeof(T));
}

// An organised 2 x 3 cloud, rows padded by 8 bytes: y float32 @0, intensity
// uint8 @4, ring uint16 @6, x float32 @8, t uint32 ns @12, z float32 @16;
// point_step 24, row_step 3 * 24 + 8.
ros2::PointCloud2 odd_cloud() {
  ros2::PointCloud2 c;
  c.header(ros2::make_header(kStamp, "os_lidar"));
  c.height(2);
  c.width(3);
  using T = ros2::PointFieldType;
  c.fields({field("y", 0, T::FLOAT32), field("intensity", 4, T::UINT8), field("ring", 6, T::UINT16),
            field("x", 8, T::FLOAT32), field("t", 12, T::UINT32), field("z", 16, T::FLOAT32)});
  c.point_step(24);
  c.row_step(3 * 24 + 8);
  std::vector<std::uint8_t> d(2 * c.row_step(), 0xEE);
  for (int r = 0; r < 2; ++r)
    for (int k = 0; k < 3; ++k) {
      const std::size_t at = r * c.row_step() + k * 24;
      const int i = 3 * r + k;
      put<float>(d, at + 0, -1.5f * i);
      put<std::uint8_t>(d, at + 4, static_cast<std::uint8_t>(10 * i));
      put<std::uint16_t>(d, at + 6, static_cast<std::uint16_t>(r));
      put<float>(d, at + 8, 0.25f + i);
      put<std::uint32_t>(d, at + 12, 1'000'000u * i);
      put<float>(d, at + 16, 2.0f * i);
    }
  c.data(d);
  return c;
}

}  // namespace

TEST(Ros2Convert, PointCloud2OfAnyLayoutGivesThePointsWrittenAtTheirOffsets) {
  auto s = dataset::scan_event(odd_cloud(), "rt/os/points");
  ASSERT_TRUE(s.ok()) << s.message();
  EXPECT_EQ(s->stamp_ns, kStamp);
  ASSERT_EQ(s->num_points(), 6u);
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(s->xyz[3 * i], 0.25f + i) << i;
    EXPECT_EQ(s->xyz[3 * i + 1], -1.5f * i) << i;
    EXPECT_EQ(s->xyz[3 * i + 2], 2.0f * i) << i;
    EXPECT_EQ(s->intensity[i], 10.0f * i) << i;
    EXPECT_EQ(s->ring[i], i / 3) << i;
    EXPECT_EQ(s->time_offset_ns[i], 1'000'000 * i) << i;
  }
}

TEST(Ros2Convert, Float64PointsAndTheOtherTimeConventions) {
  ros2::PointCloud2 c;
  c.header(ros2::make_header(kStamp, "hesai"));
  c.height(1);
  c.width(2);
  using T = ros2::PointFieldType;
  c.fields({field("x", 0, T::FLOAT64), field("y", 8, T::FLOAT64), field("z", 16, T::FLOAT64),
            field("timestamp", 24, T::FLOAT64)});
  c.point_step(32);
  c.row_step(0);  // some drivers leave it 0 for one row
  std::vector<std::uint8_t> d(64);
  for (int i = 0; i < 2; ++i) {
    put<double>(d, 32 * i + 0, 1.0 + i);
    put<double>(d, 32 * i + 8, -2.0);
    put<double>(d, 32 * i + 16, 3.5);
    put<double>(d, 32 * i + 24, 1'700'000'000.0 + 0.0625 * i);  // absolute seconds
  }
  c.data(d);
  auto s = dataset::scan_event(c, "rt/hesai/points");
  ASSERT_TRUE(s.ok()) << s.message();
  EXPECT_EQ(s->xyz, (std::vector<float>{1, -2, 3.5f, 2, -2, 3.5f}));
  EXPECT_TRUE(s->intensity.empty());
  EXPECT_TRUE(s->ring.empty());
  // 1.7e9 + 0.0625 s is exact in float64 to ~0.2 us: 62.5 ms within 1 us.
  EXPECT_EQ(s->time_offset_ns[0], 0);
  EXPECT_NEAR(s->time_offset_ns[1], 62'500'000, 1000);

  // A float64 beyond float's range is clamped, not undefined behaviour.
  ros2::PointCloud2 far = c;
  put<double>(far.data(), 0, 1e300);
  auto sf = dataset::scan_event(far, "rt/hesai/points");
  ASSERT_TRUE(sf.ok()) << sf.message();
  EXPECT_EQ(sf->xyz[0], std::numeric_limits<float>::max());

  // Velodyne: float32 seconds since the sweep start.
  ros2::PointCloud2 v = c;
  v.fields()[3] = field("time", 24, T::FLOAT32);
  put<float>(d, 24, 0.0f);
  put<float>(d, 56, 0.05f);
  v.data(d);
  auto sv = dataset::scan_event(v, "rt/velodyne_points");
  ASSERT_TRUE(sv.ok()) << sv.message();
  EXPECT_EQ(sv->time_offset_ns[1], std::llround(static_cast<double>(0.05f) * 1e9));
}

TEST(Ros2Convert, BadCloudsAreErrorsNamingTheTopic) {
  auto c = odd_cloud();
  c.data().resize(c.data().size() - 9);  // the last point's z is cut (the row padding is 8)
  auto r = dataset::scan_event(c, "rt/os/points");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("rt/os/points"), std::string::npos) << r.message();
  EXPECT_NE(r.message().find("do not fit"), std::string::npos) << r.message();
  c = odd_cloud();
  c.fields()[5].offset(0xFFFFFFFEu);  // z far outside the point: not a usable field
  r = dataset::scan_event(c, "rt/os/points");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("without x, y, z"), std::string::npos) << r.message();
  c = odd_cloud();
  c.row_step(24);  // rows shorter than width x point_step
  EXPECT_FALSE(dataset::scan_event(c, "rt/os/points").ok());
  c = odd_cloud();
  c.is_bigendian(true);
  r = dataset::scan_event(c, "rt/os/points");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("big-endian"), std::string::npos);
  c = odd_cloud();
  c.height(0x10000);
  c.width(0x10000);  // 2^32 points: the size check must not overflow
  EXPECT_FALSE(dataset::scan_event(c, "rt/os/points").ok());
}

namespace {
Rig two_cameras() {
  Rig rig;
  rig.cameras.push_back({"front", Camera(PinholeRadtan<double>::make_default(), 4, 3), Eigen::Isometry3d::Identity()});
  rig.cameras.push_back({"back", Camera(PinholeRadtan<double>::make_default(), 4, 3), Eigen::Isometry3d::Identity()});
  rig.lidar = RigLidar{"os_lidar", Eigen::Isometry3d::Identity()};
  return rig;
}
ros2::Image mono(std::int64_t stamp, std::uint32_t w, std::uint32_t h) {
  ros2::Image m;
  m.header(ros2::make_header(stamp, "cam"));
  m.width(w);
  m.height(h);
  m.encoding("mono8");
  m.step(w);
  std::vector<std::uint8_t> d(w * h);
  for (std::size_t i = 0; i < d.size(); ++i) d[i] = static_cast<std::uint8_t>(3 * i + stamp % 7);
  m.data(d);
  return m;
}
}  // namespace

TEST(Ros2InputNode, ImagesGetStampsFramesAndATraceStage) {
  ros2bridge::Ros2Input in(two_cameras());
  auto a = in.image(mono(kStamp, 4, 3), 0, "/cam0/image_raw");
  auto b = in.image(mono(kStamp, 4, 3), 1, "/cam1/image_raw");
  auto c = in.image(mono(kStamp + 50'000'000, 4, 3), 0, "/cam0/image_raw");
  ASSERT_TRUE(a.ok() && b.ok() && c.ok()) << a.message() << b.message() << c.message();
  EXPECT_EQ(a->trace().exposure_ns(), kStamp);
  EXPECT_EQ(a->trace().frame_seq(), b->trace().frame_seq());  // same stamp: one rig frame
  EXPECT_EQ(c->trace().frame_seq(), a->trace().frame_seq() + 1);
  EXPECT_EQ(c->image_seq(), 1u);
  EXPECT_EQ(b->camera_index(), 1u);
  EXPECT_EQ(b->camera_name().to_string(), "back");
  EXPECT_EQ(a->data(), mono(kStamp, 4, 3).data());
  ASSERT_EQ(a->trace().stages().size(), 1u);
  EXPECT_EQ(a->trace().stages()[0].stage().to_string(), "ros2_input");
  auto s = in.scan(odd_cloud(), "/os/points");
  ASSERT_TRUE(s.ok()) << s.message();
  EXPECT_EQ(s->trace().frame_seq(), c->trace().frame_seq());
  EXPECT_EQ(s->sensor_name().to_string(), "os_lidar");
  EXPECT_EQ(s->num_points(), 6u);
}

TEST(Ros2InputNode, AnImageThatDoesNotFitTheRigIsAnErrorNamingBoth) {
  ros2bridge::Ros2Input in(two_cameras());
  auto r = in.image(mono(kStamp, 5, 3), 1, "/cam1/image_raw");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("/cam1/image_raw"), std::string::npos) << r.message();
  EXPECT_NE(r.message().find("5x3"), std::string::npos) << r.message();
  EXPECT_NE(r.message().find("'back'"), std::string::npos) << r.message();
  auto bad = mono(kStamp, 4, 3);
  bad.encoding("yuv422");
  r = in.image(bad, 0, "/cam0/image_raw");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("'yuv422'"), std::string::npos) << r.message();
  bad = mono(kStamp, 4, 3);
  bad.data().pop_back();
  EXPECT_FALSE(in.image(bad, 0, "/cam0/image_raw").ok());
  EXPECT_FALSE(in.image(mono(kStamp, 4, 3), 2, "/cam2/image_raw").ok());
  ros2::CompressedImage junk;
  junk.format("jpeg");
  junk.data({1, 2, 3});
  r = in.image(junk, 0, "/cam0/image_raw/compressed");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("not png or jpeg"), std::string::npos) << r.message();
}
