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
#include "tests/dataset/ros2_bag_fixture.hpp"

using namespace omnislam;


TEST(Ros2Bag, ImagesCompressedImagesCloudsAndCameraInfoBecomeOurEvents) {
  const auto bag = omnislam::testing::write_ros2_bag("omnislam_ros2.mcap");
  const std::string& path = bag.path;
  const cv::Mat &mono0 = bag.mono0, &mono1 = bag.mono1, &colour = bag.colour;
  const auto& pts = bag.pts;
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

  // Stamp order (the file holds them in arrival order): cam0 and cam1 at
  // .000000005, the scan at .000000007, cam0 at .100000005.
  for (std::size_t i = 2; i < events.size(); ++i) {
    EXPECT_LE(dataset::event_stamp(events[i - 1]), dataset::event_stamp(events[i]));
  }
  std::vector<const dataset::ImageEvent*> cam0;
  for (const auto& e : events)
    if (auto* im = std::get_if<dataset::ImageEvent>(&e); im && im->camera_index == 0) cam0.push_back(im);
  ASSERT_EQ(cam0.size(), 2u);
  dataset::FrameCounter frames;
  for (int k = 0; k < 2; ++k) {
    const auto& im = *cam0[k];
    const msg::Image m = dataset::to_msg(im, frames.on_image(im.stamp_ns), k, "cam0");
    EXPECT_EQ(m.trace().exposure_ns(), 1'700'000'000'000'000'000ll + 100'000'000ll * k + 5);
    EXPECT_EQ(m.camera_index(), 0u);
    EXPECT_EQ(m.encoding().to_string(), "mono8");
    EXPECT_EQ(m.width(), 16u);
    EXPECT_EQ(m.step(), 16u);
    const cv::Mat& want = k ? mono1 : mono0;
    EXPECT_EQ(m.data(), std::vector<std::uint8_t>(want.datastart, want.dataend));
  }
  const auto& ci = std::get<dataset::ImageEvent>(events[2]);
  EXPECT_EQ(ci.camera_index, 1);
  EXPECT_EQ(ci.encoding, "png");
  EXPECT_EQ(ci.stamp_ns, 1'700'000'000'000'000'005ll);
  const cv::Mat decoded = cv::imdecode(ci.data, cv::IMREAD_UNCHANGED);
  EXPECT_EQ(cv::norm(decoded, colour, cv::NORM_INF), 0.0);
  const auto& sc = std::get<dataset::ScanEvent>(events[3]);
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
  EXPECT_EQ(pcm.trace().frame_seq(), 1u);  // frames counted above: both cam0 images seen
}
