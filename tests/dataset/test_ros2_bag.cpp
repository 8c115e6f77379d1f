// A ROS 2 bag as `ros2 bag record -s mcap` writes it (profile ros2, ros2msg
// schemas, CDR messages), built here from the published sensor_msgs
// definitions (no real public bag is on this machine), read as a dataset and
// turned into our messages: stamps, pixels, points and CameraInfo intrinsics.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include <opencv2/imgcodecs.hpp>

#include "common/dataset/convert.hpp"
#include "common/dataset/dataset.hpp"
#include "common/mcap/writer.hpp"
#include "tests/dataset/dataset_fixtures.hpp"

using namespace omnislam;

namespace {

// XCDR1 little endian as rmw writes it: alignment counted after the 4-byte
// encapsulation header, strings with their NUL, sequences with a uint32 length.
class CdrOut {
 public:
  CdrOut() : b_{0x00, 0x01, 0x00, 0x00} {}
  template <class T>
  CdrOut& put(T v) {
    while ((b_.size() - 4) % sizeof(T)) b_.push_back(0);
    const auto* p = reinterpret_cast<const std::uint8_t*>(&v);
    b_.insert(b_.end(), p, p + sizeof(T));
    return *this;
  }
  CdrOut& str(const std::string& s) {
    put<std::uint32_t>(static_cast<std::uint32_t>(s.size() + 1));
    b_.insert(b_.end(), s.begin(), s.end());
    b_.push_back(0);
    return *this;
  }
  CdrOut& bytes(const std::vector<std::uint8_t>& v) {
    put<std::uint32_t>(static_cast<std::uint32_t>(v.size()));
    b_.insert(b_.end(), v.begin(), v.end());
    return *this;
  }
  CdrOut& header(std::int32_t sec, std::uint32_t nsec, const std::string& frame) {
    return put(sec).put(nsec).str(frame);
  }
  const std::vector<std::uint8_t>& data() const { return b_; }

 private:
  std::vector<std::uint8_t> b_;
};

const std::string kSep = "\n" + std::string(80, '=') + "\n";
const std::string kHeaderDeps = kSep + "MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n" +
                                kSep + "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n";
const std::string kImageMsg =
    "std_msgs/Header header\nuint32 height\nuint32 width\nstring encoding\nuint8 is_bigendian\n"
    "uint32 step\nuint8[] data" + kHeaderDeps;
const std::string kCompressedMsg = "std_msgs/Header header\nstring format\nuint8[] data" + kHeaderDeps;
const std::string kInfoMsg =
    "std_msgs/Header header\nuint32 height\nuint32 width\nstring distortion_model\nfloat64[] d\n"
    "float64[9] k\nfloat64[9] r\nfloat64[12] p\nuint32 binning_x\nuint32 binning_y\n"
    "RegionOfInterest roi" + kHeaderDeps + kSep +
    "MSG: sensor_msgs/RegionOfInterest\nuint32 x_offset\nuint32 y_offset\nuint32 height\nuint32 width\nbool do_rectify\n";
const std::string kCloudMsg =
    "std_msgs/Header header\nuint32 height\nuint32 width\nPointField[] fields\nbool is_bigendian\n"
    "uint32 point_step\nuint32 row_step\nuint8[] data\nbool is_dense" + kHeaderDeps + kSep +
    "MSG: sensor_msgs/PointField\nuint8 INT8=1\nuint8 UINT8=2\nuint8 INT16=3\nuint8 UINT16=4\n"
    "uint8 INT32=5\nuint8 UINT32=6\nuint8 FLOAT32=7\nuint8 FLOAT64=8\nstring name\nuint32 offset\n"
    "uint8 datatype\nuint32 count\n";

std::vector<std::uint8_t> camera_info(std::int32_t sec, std::uint32_t nsec, std::uint32_t w,
                                      std::uint32_t h, double fx, double fy, double cx, double cy) {
  CdrOut c;
  c.header(sec, nsec, "cam").put<std::uint32_t>(h).put<std::uint32_t>(w).str("plumb_bob");
  c.put<std::uint32_t>(5);
  for (double d : {0.01, -0.002, 0.0005, 0.0001, 0.0}) c.put(d);
  for (double k : {fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0}) c.put(k);
  for (int i = 0; i < 9; ++i) c.put<double>(i % 4 == 0 ? 1.0 : 0.0);
  for (int i = 0; i < 12; ++i) c.put<double>(0.0);
  c.put<std::uint32_t>(0).put<std::uint32_t>(0);
  c.put<std::uint32_t>(0).put<std::uint32_t>(0).put<std::uint32_t>(0).put<std::uint32_t>(0).put<std::uint8_t>(0);
  return c.data();
}

struct Point {
  float x, y, z, intensity;
  std::uint16_t ring;
  std::uint16_t pad;
  float time;
};

}  // namespace

TEST(Ros2Bag, ImagesCompressedImagesCloudsAndCameraInfoBecomeOurEvents) {
  const std::string path = (std::filesystem::path(::testing::TempDir()) / "omnislam_ros2.mcap").string();
  const cv::Mat mono0 = omnislam::testing::test_image(0, 0, 16, 12, false), mono1 = omnislam::testing::test_image(0, 1, 16, 12, false);
  const cv::Mat colour = omnislam::testing::test_image(1, 0, 20, 10, true);
  std::vector<std::uint8_t> png;
  ASSERT_TRUE(cv::imencode(".png", colour, png));
  std::vector<Point> pts = {{1, 2, 3, 10, 5, 0, 0.0f}, {4, 5, 6, 20, 6, 0, 0.05f}, {7, 8, 9, 30, 7, 0, 0.099f}};
  {
    mcap::WriterOptions o;
    o.profile = "ros2";
    o.library = "rosbag2 (test)";
    auto w = mcap::Writer::open(path, o);
    ASSERT_TRUE(w.ok());
    auto schema = [&](const std::string& name, const std::string& text) {
      return *(*w)->add_schema(name, "ros2msg", std::span(reinterpret_cast<const std::uint8_t*>(text.data()), text.size()));
    };
    const auto s_img = schema("sensor_msgs/msg/Image", kImageMsg);
    const auto s_cmp = schema("sensor_msgs/msg/CompressedImage", kCompressedMsg);
    const auto s_info = schema("sensor_msgs/msg/CameraInfo", kInfoMsg);
    const auto s_pc = schema("sensor_msgs/msg/PointCloud2", kCloudMsg);
    const mcap::KeyValues qos = {{"offered_qos_profiles", "- history: 3\n  depth: 0\n"}};
    const auto c_info0 = *(*w)->add_channel(s_info, "/cam0/camera_info", "cdr", qos);
    const auto c_info1 = *(*w)->add_channel(s_info, "/cam1/camera_info", "cdr", qos);
    const auto c_img0 = *(*w)->add_channel(s_img, "/cam0/image_raw", "cdr", qos);
    const auto c_img1 = *(*w)->add_channel(s_cmp, "/cam1/image_raw/compressed", "cdr", qos);
    const auto c_pc = *(*w)->add_channel(s_pc, "/lidar/points", "cdr", qos);
    std::uint32_t seq = 0;
    auto put = [&](std::uint16_t ch, std::uint64_t t, const std::vector<std::uint8_t>& d) {
      ASSERT_TRUE((*w)->write_message(ch, seq++, t, t, d).ok());
    };
    put(c_info0, 10, camera_info(1700000000, 0, 16, 12, 30.0, 31.0, 8.0, 6.0));
    put(c_info1, 11, camera_info(1700000000, 0, 20, 10, 50.0, 51.0, 10.0, 5.0));
    for (int k = 0; k < 2; ++k) {
      const cv::Mat& m = k ? mono1 : mono0;
      CdrOut img;
      img.header(1700000000, 100000000u * k + 5, "cam0").put<std::uint32_t>(12).put<std::uint32_t>(16).str("mono8");
      img.put<std::uint8_t>(0).put<std::uint32_t>(16).bytes(std::vector<std::uint8_t>(m.datastart, m.dataend));
      put(c_img0, 100 + k, img.data());
    }
    CdrOut cmp;
    cmp.header(1700000000, 5, "cam1").str("png").bytes(png);
    put(c_img1, 102, cmp.data());
    CdrOut pc;
    pc.header(1700000000, 7, "lidar").put<std::uint32_t>(1).put<std::uint32_t>(3).put<std::uint32_t>(6);
    const std::pair<const char*, std::pair<std::uint32_t, std::uint8_t>> fields[] = {
        {"x", {0, 7}}, {"y", {4, 7}}, {"z", {8, 7}}, {"intensity", {12, 7}}, {"ring", {16, 4}}, {"time", {20, 7}}};
    for (const auto& [name, f] : fields) pc.str(name).put<std::uint32_t>(f.first).put<std::uint8_t>(f.second).put<std::uint32_t>(1);
    std::vector<std::uint8_t> raw(pts.size() * sizeof(Point));
    std::memcpy(raw.data(), pts.data(), raw.size());
    pc.put<std::uint8_t>(0).put<std::uint32_t>(sizeof(Point)).put<std::uint32_t>(static_cast<std::uint32_t>(raw.size()));
    pc.bytes(raw).put<std::uint8_t>(1);
    put(c_pc, 103, pc.data());
    ASSERT_TRUE((*w)->close().ok());
  }

  dataset::DatasetOptions quiet;
  std::vector<std::string> warnings;
  quiet.on_warning = [&](const std::string& w) { warnings.push_back(w); };
  auto r = dataset::open_dataset(path, quiet);
  ASSERT_TRUE(r.ok()) << r.message();
  std::vector<dataset::Event> events;
  while (true) {
    auto e = (*r)->next();
    ASSERT_TRUE(e.ok()) << e.message();
    if (!*e) break;
    events.push_back(std::move(**e));
  }
  ASSERT_EQ(events.size(), 5u) << ::testing::PrintToString(warnings);
  const auto& cal = std::get<dataset::CalibrationEvent>(events[0]);
  ASSERT_EQ(cal.rig.cameras.size(), 2u);
  EXPECT_EQ(cal.rig.cameras[0].name, "/cam0/image_raw");
  EXPECT_EQ(cal.rig.cameras[1].camera.width(), 20);
  const auto p0 = cal.rig.cameras[0].camera.model().params_vector();
  EXPECT_DOUBLE_EQ(p0[0], 30.0);
  EXPECT_DOUBLE_EQ(p0[1], 31.0);
  EXPECT_DOUBLE_EQ(p0[2], 8.0);
  EXPECT_DOUBLE_EQ(p0[4], 0.01);
  const auto p1 = cal.rig.cameras[1].camera.model().params_vector();
  EXPECT_DOUBLE_EQ(p1[0], 50.0);

  dataset::FrameCounter frames;
  for (int k = 0; k < 2; ++k) {
    const auto& im = std::get<dataset::ImageEvent>(events[1 + k]);
    const msg::Image m = dataset::to_msg(im, frames.on_image(im.stamp_ns), k, "cam0");
    EXPECT_EQ(m.trace().exposure_ns(), 1'700'000'000'000'000'000ll + 100'000'000ll * k + 5);
    EXPECT_EQ(m.camera_index(), 0u);
    EXPECT_EQ(m.encoding().to_string(), "mono8");
    EXPECT_EQ(m.width(), 16u);
    EXPECT_EQ(m.step(), 16u);
    const cv::Mat& want = k ? mono1 : mono0;
    EXPECT_EQ(m.data(), std::vector<std::uint8_t>(want.datastart, want.dataend));
  }
  const auto& ci = std::get<dataset::ImageEvent>(events[3]);
  EXPECT_EQ(ci.camera_index, 1);
  EXPECT_EQ(ci.encoding, "png");
  EXPECT_EQ(ci.stamp_ns, 1'700'000'000'000'000'005ll);
  const cv::Mat decoded = cv::imdecode(ci.data, cv::IMREAD_UNCHANGED);
  EXPECT_EQ(cv::norm(decoded, colour, cv::NORM_INF), 0.0);
  const auto& sc = std::get<dataset::ScanEvent>(events[4]);
  EXPECT_EQ(sc.stamp_ns, 1'700'000'000'000'000'007ll);
  EXPECT_EQ(sc.xyz, (std::vector<float>{1, 2, 3, 4, 5, 6, 7, 8, 9}));
  EXPECT_EQ(sc.intensity, (std::vector<float>{10, 20, 30}));
  EXPECT_EQ(sc.ring, (std::vector<std::uint16_t>{5, 6, 7}));
  // float32 seconds to the nearest ns (0.05f is 0.0500000007 s).
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(sc.time_offset_ns[i], std::llround(static_cast<double>(pts[i].time) * 1e9));
  }
  EXPECT_EQ(sc.time_offset_ns[1], 50'000'001);
  const msg::PointCloud pcm = dataset::to_msg(sc, frames.current(), 0);
  EXPECT_EQ(pcm.num_points(), 3u);
  EXPECT_EQ(pcm.trace().frame_seq(), 1u);  // the second image frame had started
}
