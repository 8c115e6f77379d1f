// The replayer class in-process over DDS (loopback, domains 64..67): every
// message stamped and numbered as documented, late calibration readers get
// the calibration, lockstep waits for each frame's acknowledgement, the
// start/end window, dropouts, a ROS 2 bag, and config errors that name the key.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <deque>
#include <map>
#include <mutex>
#include <optional>
#include <thread>

#include "common/transport/service.hpp"
#include "common/transport/topics.hpp"
#include "services/sensor_replayer/replayer.hpp"
#include "tests/dataset/ros2_bag_fixture.hpp"

#include <opencv2/imgproc.hpp>

using namespace omnislam;
using namespace std::chrono_literals;

namespace {

std::unique_ptr<transport::Participant> participant(const std::string& dds, int domain) {
  auto cfg = transport::TransportConfig::from_yaml_file(std::string(OMNISLAM_DEPLOY_DIR) +
                                                        "/transport-loopback-" + dds + ".yaml");
  EXPECT_TRUE(cfg.ok()) << cfg.message();
  cfg->domain_id = domain;
  auto p = transport::create_participant(*cfg);
  EXPECT_TRUE(p.ok()) << p.message();
  return std::move(*p);
}

std::filesystem::path folder(const std::string& name, omnislam::testing::FolderSpec spec) {
  const auto root = std::filesystem::path(::testing::TempDir()) / ("omnislam_replayer_" + name);
  omnislam::testing::write_euroc_folder(root, spec);
  return root;
}

template <class T>
std::unique_ptr<transport::Subscriber<T>> subscribe(transport::Participant& p, const std::string& topic,
                                                    const std::string& qos) {
  typename transport::Subscriber<T>::Options o;
  o.queue_capacity = 1000;
  auto s = transport::Subscriber<T>::create(p, topic, qos, o);
  EXPECT_TRUE(s.ok()) << s.message();
  return std::move(*s);
}

}  // namespace

TEST(Replayer, RealTimeStampsFramesScansAndLateCalibrationReaders) {
  omnislam::testing::FolderSpec spec;
  spec.frames = 5;
  const auto root = folder("rt", spec);
  auto p = participant("fastdds", 64);
  auto cam0 = subscribe<msg::Image>(*p, topics::camera_image(0), "stream");
  auto cam1 = subscribe<msg::Image>(*p, topics::camera_image(1), "stream");
  auto scans = subscribe<msg::PointCloud>(*p, topics::kLidarScan, "stream");
  replay::ReplayerConfig c;
  c.input = root.string();
  c.speed = 20;
  c.sensor_qos = "stream";
  c.wait_readers = 1;
  c.progress_period_s = 0;
  auto r = replay::Replayer::create(*p, c);
  ASSERT_TRUE(r.ok()) << r.message();
  ASSERT_TRUE((*r)->run().ok());
  const auto st = (*r)->stats();
  EXPECT_EQ(st.frames, 5u);
  EXPECT_EQ(st.images, 10u);
  EXPECT_EQ(st.scans, 2u);
  for (int k = 0; k < 5; ++k) {
    for (auto* sub : {cam0.get(), cam1.get()}) {
      auto im = sub->wait_take(5s);
      ASSERT_TRUE(im.has_value()) << sub->topic() << " frame " << k;
      EXPECT_EQ(im->trace().exposure_ns(), spec.t0 + k * spec.frame_dt);
      EXPECT_EQ(im->trace().frame_seq(), static_cast<std::uint64_t>(k));
      EXPECT_EQ(im->image_seq(), static_cast<std::uint64_t>(k));
      EXPECT_EQ(im->encoding().to_string(), "mono8");
      EXPECT_EQ(im->width(), 32u);
      EXPECT_EQ(im->step(), 32u);
      ASSERT_EQ(im->trace().stages().size(), 1u);
      EXPECT_EQ(im->trace().stages()[0].stage().to_string(), "replayer");
      const cv::Mat want = omnislam::testing::test_image(static_cast<int>(im->camera_index()), k, 32, 24, false);
      EXPECT_EQ(im->data(), std::vector<std::uint8_t>(want.datastart, want.dataend));
    }
  }
  for (int k = 0; k < 2; ++k) {
    auto sc = scans->wait_take(5s);
    ASSERT_TRUE(sc.has_value());
    const TimeNs stamp = spec.t0 + k * 100'000'000 + 10'000'000;
    EXPECT_EQ(sc->trace().exposure_ns(), stamp);
    // The frame started last before the scan: frame 0 at t0, frame 2 at t0 + 100 ms.
    EXPECT_EQ(sc->trace().frame_seq(), static_cast<std::uint64_t>(2 * k));
    EXPECT_EQ(sc->num_points(), 50u);
    const auto want = omnislam::testing::test_scan(k, 50);
    EXPECT_EQ(sc->xyz()[3 * 7 + 1], want[7].y);
    EXPECT_EQ(sc->time_offset_ns()[7], std::llround(static_cast<double>(want[7].time_s) * 1e9));
  }
  // A reader that joins after the replay still gets the calibration.
  auto follower = transport::RigFollower::create(*p);
  ASSERT_TRUE(follower.ok()) << follower.message();
  auto snap = (*follower)->wait(10s);
  ASSERT_TRUE(snap.ok()) << snap.message();
  ASSERT_EQ((*snap)->rig.cameras.size(), 2u);
  auto expected = read_rig_yaml((root / "rig.yaml").string());
  ASSERT_TRUE(expected.ok());
  EXPECT_EQ((*snap)->rig.cameras[1].camera.model().params_vector(),
            expected->cameras[1].camera.model().params_vector());
  EXPECT_TRUE((*snap)->rig.lidar.has_value());
}

TEST(Replayer, LockstepPublishesTheNextFrameOnlyAfterThePoseOfThePrevious) {
  omnislam::testing::FolderSpec spec;
  spec.frames = 6;
  spec.scans = 0;
  const auto root = folder("lockstep", spec);
  auto p = participant("cyclone", 65);
  // A stand-in pipeline: for every frame (camera 1 is last), a RigPose with its
  // frame_seq; frame 2's pose comes late. It records when each was sent.
  std::atomic<int> violations{0};
  std::mutex m;
  std::map<std::uint64_t, TimeNs> pose_sent;
  auto pose_pub = transport::Publisher<msg::RigPose>::create(*p, topics::kRigPose, "state");
  ASSERT_TRUE(pose_pub.ok());
  transport::Subscriber<msg::Image>::Options o;
  o.queue_capacity = 100;
  std::vector<std::uint64_t> frames_seen;
  o.on_message = [&](msg::Image&& im) {
    std::lock_guard<std::mutex> lock(m);
    const std::uint64_t f = im.trace().frame_seq();
    frames_seen.push_back(f);
    if (f > 0 && !pose_sent.count(f - 1)) ++violations;  // frame f before pose f-1
  };
  auto cam1 = transport::Subscriber<msg::Image>::create(*p, topics::camera_image(1), "stream", o);
  ASSERT_TRUE(cam1.ok());
  auto cam0 = subscribe<msg::Image>(*p, topics::camera_image(0), "stream");
  auto calibration = transport::RigFollower::create(*p);
  ASSERT_TRUE(calibration.ok());
  std::atomic<bool> done{false};
  std::thread pipeline([&] {
    std::uint64_t next = 0;
    while (!done) {
      std::size_t n;
      {
        std::lock_guard<std::mutex> lock(m);
        n = frames_seen.size();
      }
      if (n > next) {
        if (next == 2) std::this_thread::sleep_for(300ms);
        msg::RigPose pose;
        pose.trace().frame_seq(next);
        {
          std::lock_guard<std::mutex> lock(m);
          pose_sent[next] = steady_now_ns();
        }
        (void)(*pose_pub)->publish(pose);
        ++next;
      }
      std::this_thread::sleep_for(2ms);
    }
  });
  replay::ReplayerConfig c;
  c.input = root.string();
  c.lockstep = true;
  c.ack_source = "pose";
  c.ack_timeout_s = 20;
  c.wait_timeout_s = 10;
  c.progress_period_s = 0;
  auto r = replay::Replayer::create(*p, c);
  ASSERT_TRUE(r.ok()) << r.message();
  ASSERT_TRUE((*r)->run().ok());
  done = true;
  pipeline.join();
  EXPECT_EQ((*r)->stats().ack_timeouts, 0u);
  EXPECT_EQ((*r)->stats().frames, 6u);
  EXPECT_EQ(violations.load(), 0);
  std::lock_guard<std::mutex> lock(m);
  EXPECT_EQ(frames_seen, (std::vector<std::uint64_t>{0, 1, 2, 3, 4, 5}));
}

TEST(Replayer, LockstepPublishesAFramesScansBeforeWaitingForItsAcknowledgement) {
  // A stand-in depth stage: it acknowledges frame k only when it has the
  // images of frame k and every scan stamped inside frame k's window (as a
  // depth registration needs the scan that covers the exposure). Scans come
  // after the images of their frame in the data (stamps t0 + 10 ms, + 110 ms).
  omnislam::testing::FolderSpec spec;
  spec.frames = 4;
  spec.scans = 2;
  const auto root = folder("lockstep_scans", spec);
  auto p = participant("fastdds", 66);
  std::mutex m;
  std::map<std::uint64_t, int> images_of, scans_of;  // frame -> count received
  auto frame_of_stamp = [&](TimeNs t) { return static_cast<std::uint64_t>((t - spec.t0) / spec.frame_dt); };
  std::map<std::uint64_t, int> scans_expected;
  for (int k = 0; k < spec.scans; ++k) ++scans_expected[frame_of_stamp(spec.t0 + k * 100'000'000 + 10'000'000)];
  transport::Subscriber<msg::Image>::Options io;
  io.on_message = [&](msg::Image&& im) {
    std::lock_guard<std::mutex> lock(m);
    ++images_of[im.trace().frame_seq()];
  };
  transport::Subscriber<msg::PointCloud>::Options so;
  so.on_message = [&](msg::PointCloud&& sc) {
    std::lock_guard<std::mutex> lock(m);
    ++scans_of[sc.trace().frame_seq()];
  };
  auto cam0 = transport::Subscriber<msg::Image>::create(*p, topics::camera_image(0), "stream", io);
  auto cam1 = transport::Subscriber<msg::Image>::create(*p, topics::camera_image(1), "stream", io);
  auto scans = transport::Subscriber<msg::PointCloud>::create(*p, topics::kLidarScan, "stream", so);
  auto pose_pub = transport::Publisher<msg::RigPose>::create(*p, topics::kRigPose, "state");
  auto calibration = transport::RigFollower::create(*p);  // the stage's calibration reader
  ASSERT_TRUE(cam0.ok() && cam1.ok() && scans.ok() && pose_pub.ok() && calibration.ok());
  std::atomic<bool> done{false};
  std::thread stage([&] {
    std::uint64_t next = 0;
    while (!done) {
      bool ready;
      {
        std::lock_guard<std::mutex> lock(m);
        ready = images_of[next] == spec.cameras && scans_of[next] == scans_expected[next];
      }
      if (ready) {
        msg::RigPose pose;
        pose.trace().frame_seq(next++);
        (void)(*pose_pub)->publish(pose);
      }
      std::this_thread::sleep_for(2ms);
    }
  });
  replay::ReplayerConfig c;
  c.input = root.string();
  c.lockstep = true;
  c.ack_source = "pose";
  c.ack_timeout_s = 3;  // a frame whose scan is held back would wait this long
  c.wait_timeout_s = 10;
  c.progress_period_s = 0;
  auto r = replay::Replayer::create(*p, c);
  ASSERT_TRUE(r.ok()) << r.message();
  ASSERT_TRUE((*r)->run().ok());
  done = true;
  stage.join();
  EXPECT_EQ((*r)->stats().ack_timeouts, 0u);
  EXPECT_EQ((*r)->stats().frames, 4u);
  EXPECT_EQ((*r)->stats().scans, 2u);
  std::lock_guard<std::mutex> lock(m);
  for (const auto& [frame, n] : scans_expected) EXPECT_EQ(scans_of[frame], n) << "frame " << frame;
}

// Live: a stand-in pipeline that poses each frame (once both cameras' images
// are in) `pose_delay` after it arrived. Returns the frames each camera got
// and the replayer's stats.
struct LiveRun {
  std::vector<std::uint64_t> cam0, cam1, posed;
  replay::ReplayerStats stats;
};
LiveRun run_live(const std::filesystem::path& root, int domain, int max_in_flight, std::chrono::milliseconds pose_delay) {
  auto p = participant("fastdds", domain);
  LiveRun out;
  std::mutex m;
  std::map<std::uint64_t, int> images_of;  // frame -> images in
  std::deque<std::pair<std::uint64_t, std::chrono::steady_clock::time_point>> to_pose;
  auto pose_pub = transport::Publisher<msg::RigPose>::create(*p, topics::kRigPose, "state");
  EXPECT_TRUE(pose_pub.ok());
  auto on_image = [&](std::vector<std::uint64_t>* seen) {
    return [&, seen](msg::Image&& im) {
      std::lock_guard<std::mutex> lock(m);
      const std::uint64_t f = im.trace().frame_seq();
      seen->push_back(f);
      if (++images_of[f] == 2) to_pose.push_back({f, std::chrono::steady_clock::now() + pose_delay});
    };
  };
  transport::Subscriber<msg::Image>::Options o0, o1;
  o0.queue_capacity = o1.queue_capacity = 100;
  o0.on_message = on_image(&out.cam0);
  o1.on_message = on_image(&out.cam1);
  auto cam0 = transport::Subscriber<msg::Image>::create(*p, topics::camera_image(0), "stream", o0);
  auto cam1 = transport::Subscriber<msg::Image>::create(*p, topics::camera_image(1), "stream", o1);
  EXPECT_TRUE(cam0.ok() && cam1.ok());
  std::atomic<bool> done{false};
  std::thread pipeline([&] {  // one frame at a time, as a slow optimiser
    while (!done) {
      std::optional<std::uint64_t> f;
      {
        std::lock_guard<std::mutex> lock(m);
        if (!to_pose.empty() && std::chrono::steady_clock::now() >= to_pose.front().second) {
          f = to_pose.front().first;
          to_pose.pop_front();
          // The next frame's work starts now: it is posed pose_delay from here at the earliest.
          if (!to_pose.empty())
            to_pose.front().second = std::max(to_pose.front().second, std::chrono::steady_clock::now() + pose_delay);
          out.posed.push_back(*f);
        }
      }
      if (f) {
        msg::RigPose pose;
        pose.trace().frame_seq(*f);
        (void)(*pose_pub)->publish(pose);
      }
      std::this_thread::sleep_for(1ms);
    }
  });
  replay::ReplayerConfig c;
  c.input = root.string();
  c.speed = 1;
  c.sensor_qos = "stream";
  c.wait_readers = 1;
  c.max_in_flight = max_in_flight;
  c.progress_period_s = 0;
  auto r = replay::Replayer::create(*p, c);
  EXPECT_TRUE(r.ok()) << r.message();
  if (r.ok()) {
    EXPECT_TRUE((*r)->run().ok());
    out.stats = (*r)->stats();
  } else {
    ADD_FAILURE() << r.message();
  }
  std::this_thread::sleep_for(pose_delay * 4);
  done = true;
  pipeline.join();
  std::lock_guard<std::mutex> lock(m);
  return out;
}

TEST(Replayer, LiveAdmissionSkipsWholeFramesAtTheInputWhenThePipelineFallsBehind) {
  omnislam::testing::FolderSpec spec;
  spec.frames = 24;
  spec.scans = 0;
  spec.frame_dt = 50'000'000;  // 20 Hz in, 8 Hz out (125 ms per pose): the pipeline cannot keep up
  const auto root = folder("admission", spec);
  const LiveRun a = run_live(root, 66, 1, 125ms);
  // Frames are skipped at the input, whole: both cameras see the same frames,
  // and every frame published is posed.
  EXPECT_GT(a.stats.frames_skipped, 5u);
  EXPECT_EQ(a.stats.frames + a.stats.frames_skipped, 24u);
  EXPECT_EQ(a.cam0, a.cam1);
  EXPECT_EQ(a.cam0.size(), a.stats.frames);
  EXPECT_EQ(a.posed, a.cam0);
  EXPECT_TRUE(std::is_sorted(a.cam0.begin(), a.cam0.end()));
  EXPECT_EQ(a.cam0.front(), 0u);
  // Without admission every frame goes out and the backlog grows instead.
  const LiveRun b = run_live(root, 66, 0, 125ms);
  EXPECT_EQ(b.stats.frames_skipped, 0u);
  EXPECT_EQ(b.stats.frames, 24u);
  EXPECT_EQ(b.cam0.size(), 24u);
  EXPECT_LT(b.posed.size(), 24u);  // still working through the backlog when the replay ended + 0.5 s
}

TEST(Replayer, StartAndEndWindowAndPngPassThrough) {
  omnislam::testing::FolderSpec spec;
  spec.frames = 10;
  spec.scans = 0;
  spec.cameras = 1;
  const auto root = folder("window", spec);
  auto p = participant("fastdds", 66);
  auto cam0 = subscribe<msg::Image>(*p, topics::camera_image(0), "stream");
  replay::ReplayerConfig c;
  c.input = root.string();
  c.speed = 50;
  c.start_s = 0.1;   // from frame 2 (t0 + 100 ms)
  c.end_s = 0.25;    // to frame 5 (t0 + 250 ms)
  c.image_encoding = "png";
  c.sensor_qos = "stream";
  c.wait_readers = 1;
  c.progress_period_s = 0;
  auto r = replay::Replayer::create(*p, c);
  ASSERT_TRUE(r.ok()) << r.message();
  ASSERT_TRUE((*r)->run().ok());
  for (int k = 2; k <= 5; ++k) {
    auto im = cam0->wait_take(5s);
    ASSERT_TRUE(im.has_value()) << k;
    EXPECT_EQ(im->trace().exposure_ns(), spec.t0 + k * spec.frame_dt);
    EXPECT_EQ(im->trace().frame_seq(), static_cast<std::uint64_t>(k - 2));
    EXPECT_EQ(im->encoding().to_string(), "png");
    EXPECT_EQ(im->step(), 0u);
    const auto file = root / "mav0" / "cam0" / "data" / (std::to_string(spec.t0 + k * spec.frame_dt) + ".png");
    EXPECT_EQ(im->data(), omnislam::testing::file_bytes(file));
  }
  EXPECT_FALSE(cam0->wait_take(300ms).has_value());
}

// --dropout (common/dataset/dropout.hpp): the replayer withholds one camera
// in a window and blacks another in another; everything else goes as usual.
TEST(Replayer, DropoutsWithholdOneCameraAndBlackAnotherInTheirWindows) {
  omnislam::testing::FolderSpec spec;
  spec.frames = 10;
  spec.scans = 0;
  spec.cameras = 2;
  const auto root = folder("dropout", spec);
  auto p = participant("fastdds", 66);
  auto cam0 = subscribe<msg::Image>(*p, topics::camera_image(0), "stream");
  auto cam1 = subscribe<msg::Image>(*p, topics::camera_image(1), "stream");
  replay::ReplayerConfig c;
  c.input = root.string();
  c.speed = 50;
  c.sensor_qos = "stream";
  c.wait_readers = 1;
  c.progress_period_s = 0;
  // Frames are 50 ms apart: [0.1, 0.3) s holds frames 2..5, [0.2, 0.3) s frames 4 and 5.
  auto d = dataset::parse_dropouts({"cameras=1,start=0.1,duration=0.2", "cameras=0,start=0.2,duration=0.1,mode=black"});
  ASSERT_TRUE(d.ok()) << d.message();
  c.dropouts = *d;
  auto r = replay::Replayer::create(*p, c);
  ASSERT_TRUE(r.ok()) << r.message();
  ASSERT_TRUE((*r)->run().ok());
  for (int k = 0; k < 10; ++k) {
    auto im = cam0->wait_take(5s);
    ASSERT_TRUE(im.has_value()) << k;
    EXPECT_EQ(im->trace().exposure_ns(), spec.t0 + k * spec.frame_dt);
    ASSERT_EQ(im->data().size(), static_cast<std::size_t>(spec.width * spec.height)) << k;
    const bool black = std::all_of(im->data().begin(), im->data().end(), [](std::uint8_t v) { return v == 0; });
    EXPECT_EQ(black, k == 4 || k == 5) << "frame " << k;
  }
  std::vector<TimeNs> got1;
  while (auto im = cam1->wait_take(500ms)) got1.push_back(im->trace().exposure_ns());
  std::vector<TimeNs> want1;
  for (int k : {0, 1, 6, 7, 8, 9}) want1.push_back(spec.t0 + k * spec.frame_dt);
  EXPECT_EQ(got1, want1) << "camera 1 silent for frames 2..5";
  // A spec that does not parse names itself.
  auto bad = dataset::parse_dropouts({"cameras=1,start=0.1,duration=0.2", "cameras=1,start=0.1"});
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.message().find("cameras=1,start=0.1'"), std::string::npos) << bad.message();
}

TEST(Replayer, Ros2BagReplaysIntoOurMessagesWithItsStampsAndPixels) {
  const auto bag = omnislam::testing::write_ros2_bag("omnislam_replayer_ros2.mcap");
  auto p = participant("cyclone", 67);
  auto cam0 = subscribe<msg::Image>(*p, topics::camera_image(0), "stream");
  auto cam1 = subscribe<msg::Image>(*p, topics::camera_image(1), "stream");
  auto scans = subscribe<msg::PointCloud>(*p, topics::kLidarScan, "stream");
  replay::ReplayerConfig c;
  c.input = bag.path;
  c.speed = 10;
  c.sensor_qos = "stream";
  c.wait_readers = 1;
  c.progress_period_s = 0;
  auto r = replay::Replayer::create(*p, c);
  ASSERT_TRUE(r.ok()) << r.message();
  ASSERT_TRUE((*r)->run().ok());
  const TimeNs t0 = 1'700'000'000'000'000'000;
  for (int k = 0; k < 2; ++k) {
    auto im = cam0->wait_take(5s);
    ASSERT_TRUE(im.has_value()) << k;
    EXPECT_EQ(im->trace().exposure_ns(), t0 + 100'000'000ll * k + 5);
    EXPECT_EQ(im->trace().frame_seq(), static_cast<std::uint64_t>(k));
    EXPECT_EQ(im->camera_name().to_string(), "/cam0/image_raw");
    EXPECT_EQ(im->encoding().to_string(), "mono8");
    const cv::Mat& want = k ? bag.mono1 : bag.mono0;
    EXPECT_EQ(im->data(), std::vector<std::uint8_t>(want.datastart, want.dataend));
  }
  auto im1 = cam1->wait_take(5s);
  ASSERT_TRUE(im1.has_value());
  EXPECT_EQ(im1->trace().exposure_ns(), t0 + 5);
  EXPECT_EQ(im1->trace().frame_seq(), 0u);  // same stamp as cam0's first image: one frame
  EXPECT_EQ(im1->encoding().to_string(), "rgb8");  // the PNG decoded
  cv::Mat rgb;
  cv::cvtColor(bag.colour, rgb, cv::COLOR_BGR2RGB);
  EXPECT_EQ(im1->data(), std::vector<std::uint8_t>(rgb.datastart, rgb.dataend));
  auto sc = scans->wait_take(5s);
  ASSERT_TRUE(sc.has_value());
  EXPECT_EQ(sc->trace().exposure_ns(), t0 + 7);
  EXPECT_EQ(sc->trace().frame_seq(), 0u);
  EXPECT_EQ(sc->xyz(), (std::vector<float>{1, 2, 3, 4, 5, 6, 7, 8, 9}));
  EXPECT_EQ(sc->ring(), (std::vector<std::uint16_t>{5, 6, 7}));
}

TEST(Replayer, PauseHoldsTheStreamAndLoopGoesOnWithLaterStampsAndFrames) {
  omnislam::testing::FolderSpec spec;
  spec.frames = 2;
  spec.cameras = 1;
  spec.scans = 0;
  const auto root = folder("loop", spec);
  auto p = participant("cyclone", 67);
  std::mutex m;
  std::vector<std::pair<TimeNs, std::uint64_t>> got;  // (exposure, frame_seq)
  transport::Subscriber<msg::Image>::Options o;
  o.on_message = [&](msg::Image&& im) {
    std::lock_guard<std::mutex> lock(m);
    got.emplace_back(im.trace().exposure_ns(), im.trace().frame_seq());
    if (got.size() >= 6) transport::request_stop();
  };
  auto cam0 = transport::Subscriber<msg::Image>::create(*p, topics::camera_image(0), "stream", o);
  ASSERT_TRUE(cam0.ok());
  replay::ReplayerConfig c;
  c.input = root.string();
  c.speed = 5;
  c.loop = true;
  c.sensor_qos = "stream";
  c.wait_readers = 1;
  c.progress_period_s = 0;
  auto r = replay::Replayer::create(*p, c);
  ASSERT_TRUE(r.ok()) << r.message();
  transport::clear_stop_request();
  (*r)->set_paused(true);
  std::thread run([&] { EXPECT_TRUE((*r)->run().ok()); });
  std::this_thread::sleep_for(500ms);
  {
    std::lock_guard<std::mutex> lock(m);
    EXPECT_TRUE(got.empty()) << "published while paused";
  }
  (*r)->set_paused(false);
  run.join();  // the subscriber requests the stop after 6 images (3 passes)
  transport::clear_stop_request();
  std::lock_guard<std::mutex> lock(m);
  ASSERT_GE(got.size(), 6u);
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_EQ(got[i].second, i);  // frame_seq goes on across loops
    if (i > 0) {
      EXPECT_GT(got[i].first, got[i - 1].first) << i;  // stamps keep increasing
    }
  }
  // Each pass is shifted by the data span plus the first frame interval.
  EXPECT_EQ(got[2].first, spec.t0 + 2 * spec.frame_dt);
  EXPECT_EQ(got[3].first - got[2].first, spec.frame_dt);
  EXPECT_GE((*r)->stats().loops, 2u);
}

TEST(Replayer, BadConfigNamesTheKey) {
  auto p = participant("fastdds", 66);
  replay::ReplayerConfig c;
  auto r = replay::Replayer::create(*p, c);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("input"), std::string::npos);
  c.input = "/nonexistent";
  c.speed = 0;
  EXPECT_NE(replay::Replayer::create(*p, c).message().find("speed"), std::string::npos);
  c.speed = 1;
  c.ack_source = "tf";
  EXPECT_NE(replay::Replayer::create(*p, c).message().find("ack_source"), std::string::npos);
  c.ack_source = "ack";
  auto missing = replay::Replayer::create(*p, c);
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.message().find("/nonexistent"), std::string::npos);
}
