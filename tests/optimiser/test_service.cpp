// In-process == over DDS: omnislam-pose-optimiser runs as a separate process
// (Fast DDS or Cyclone DDS); this test (Fast DDS) publishes the calibration
// and a SelectedFeatures sequence in lockstep (frame k+1 after the pose of
// frame k), with one NaN bearing and one duplicate stamp, and checks that
// every RigPose, TrackingFeedback, Keyframe and MapPoints equals, bit for
// bit, what OptimiserNode computes here from the same messages; that the
// feedback of a frame arrives before its pose; and the Health counters.
// Then omnislam-sensor-replayer --lockstep --ack-source pose runs against the
// service (a stand-in budget manager turns each replayed frame into a
// SelectedFeatures with that frame's trace): no acknowledgement times out.
// Domains 120-122.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <thread>

#include "common/core/subprocess.hpp"
#include "fusion/estimation/odometry_config.hpp"
#include "common/transport/participant.hpp"
#include "common/transport/topics.hpp"
#include "common/transport/typed.hpp"
#include "tests/dataset/dataset_fixtures.hpp"
#include "tests/optimiser/synthetic_selected.hpp"
#include "tests/transport/loopback.hpp"

namespace omnislam::optimiser {
namespace {

using namespace std::chrono_literals;
using namespace testing;
using transport::Publisher;
using transport::Subscriber;

const std::string kService = OMNISLAM_OPTIMISER_SERVICE;
const std::string kReplayer = OMNISLAM_REPLAYER;
const std::string kDeploy = OMNISLAM_DEPLOY_DIR;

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

/// The trace without its wall-clock stage stamps (names kept).
msg::Trace unstamped(msg::Trace t) {
  for (auto& s : t.stages()) s.stamp_ns(0);
  return t;
}
template <class T>
T unstamped_msg(T m) {
  m.trace(unstamped(m.trace()));
  return m;
}

bool same_bits(const msg::RigPose& a, const msg::RigPose& b) {
  const auto ta = a.T_world_rig(), tb = b.T_world_rig();
  const double va[7] = {ta.translation().x(), ta.translation().y(), ta.translation().z(), ta.rotation().x(),
                        ta.rotation().y(),    ta.rotation().z(),    ta.rotation().w()};
  const double vb[7] = {tb.translation().x(), tb.translation().y(), tb.translation().z(), tb.rotation().x(),
                        tb.rotation().y(),    tb.rotation().z(),    tb.rotation().w()};
  return std::memcmp(va, vb, sizeof va) == 0 &&
         std::memcmp(a.covariance().data(), b.covariance().data(), sizeof(double) * 36) == 0;
}

/// Everything received from the service, in arrival order.
struct Inbox {
  std::mutex mutex;
  std::condition_variable cv;
  std::vector<std::pair<char, std::uint64_t>> order;  // ('f' | 'p', frame_seq)
  std::vector<msg::RigPose> poses;
  std::vector<TimeNs> pose_arrival_ns;
  std::vector<msg::TrackingFeedback> feedback;
  std::vector<msg::Keyframe> keyframes;
  std::vector<msg::MapPoints> maps;
};

struct Expected {
  std::vector<msg::RigPose> poses;
  std::vector<msg::TrackingFeedback> feedback;
  std::vector<msg::Keyframe> keyframes;
  std::vector<msg::MapPoints> maps;
};

void run(const std::string& service_vendor, int domain) {
  Sequence s = make_sequence({.frames = 30});
  // Bad input the service must survive: a NaN bearing in frame 5, frame 10 sent twice.
  s.frames[5].observations()[0].bearing_cam({std::nanf(""), 0.0f, 1.0f});
  std::vector<msg::SelectedFeatures> input(s.frames.begin(), s.frames.end());
  input.insert(input.begin() + 11, s.frames[10]);

  // Non-default options, given to the service by file and command line
  // (a service that ignored them would differ: covariance scale, map deltas).
  const std::string config = ::testing::TempDir() + "omnislam_optimiser_" + service_vendor + ".yaml";
  std::ofstream(config) << "optimiser:\n  pose_optimizer: {bearing_sigma_rad: 0.002}\n";
  OptimiserNode::Options options;
  options.odometry = must(estimation::odometry_options_from_yaml_file(config));
  ASSERT_EQ(options.odometry.pose.bearing_sigma_rad, 0.002);
  options.map_snapshot_every = 4;

  // In-process reference from the same messages (the rig rebuilt from the calibration, as the service does).
  RecordingSink rec;
  OptimiserNode local(options, rec.sink());
  ASSERT_TRUE(local.set_rig(must(msg::from_msg(s.calibration, "calibration"))).ok());
  Expected want;
  std::vector<bool> answered;
  for (const auto& f : input) {
    auto o = local.on_selected(f);
    answered.push_back(o.has_value());
    if (!o) continue;
    want.poses.push_back(o->pose);
    want.feedback.push_back(o->feedback);
    if (o->keyframe) want.keyframes.push_back(*o->keyframe);
    if (o->map_points) want.maps.push_back(*o->map_points);
  }
  ASSERT_EQ(want.poses.size(), s.frames.size());
  ASSERT_GE(want.keyframes.size(), 2u);

  Child service({kService, "--config", kDeploy + "/transport-loopback-fastdds.yaml", "--dds", service_vendor,
                 "--domain", std::to_string(domain), "--calibration-timeout-s", "60", "--optimiser-config", config,
                 "--map-snapshot-every", "4"},
                {}, ::testing::TempDir() + "omnislam_optimiser_service_" + service_vendor + ".log");
  ASSERT_TRUE(service.started());

  auto part = must(transport::create_participant(fixtures::loopback_config(transport::Backend::FastDds, domain)));
  auto calib_pub = must(Publisher<msg::RigCalibration>::create(*part, topics::kRigCalibration, "calibration"));
  auto selected_pub = must(Publisher<msg::SelectedFeatures>::create(*part, topics::kSelectedFeatures, "state"));
  Inbox in;
  auto on = [&in](auto&& fn) {
    return [&in, fn](auto&& m) {
      {
        std::lock_guard<std::mutex> lock(in.mutex);
        fn(std::move(m));
      }
      in.cv.notify_all();
    };
  };
  Subscriber<msg::RigPose>::Options po;
  po.on_message = on([&in](msg::RigPose&& m) {
    in.order.emplace_back('p', m.trace().frame_seq());
    in.pose_arrival_ns.push_back(now_ns());
    in.poses.push_back(std::move(m));
  });
  Subscriber<msg::TrackingFeedback>::Options fo;
  fo.on_message = on([&in](msg::TrackingFeedback&& m) {
    in.order.emplace_back('f', m.trace().frame_seq());
    in.feedback.push_back(std::move(m));
  });
  Subscriber<msg::Keyframe>::Options ko;
  ko.on_message = on([&in](msg::Keyframe&& m) { in.keyframes.push_back(std::move(m)); });
  Subscriber<msg::MapPoints>::Options mo;
  mo.on_message = on([&in](msg::MapPoints&& m) { in.maps.push_back(std::move(m)); });
  auto pose_sub = must(Subscriber<msg::RigPose>::create(*part, topics::kRigPose, "state", po));
  auto feedback_sub = must(Subscriber<msg::TrackingFeedback>::create(*part, topics::kTrackingFeedback, "state", fo));
  auto keyframe_sub = must(Subscriber<msg::Keyframe>::create(*part, topics::kKeyframe, "state", ko));
  auto map_sub = must(Subscriber<msg::MapPoints>::create(*part, topics::kMapPoints, "state", mo));
  auto health_sub = must(Subscriber<msg::Health>::create(*part, topics::kHealth, "health"));

  ASSERT_TRUE(calib_pub->publish(s.calibration).ok());
  // The service subscribes to the selected features once it has the calibration.
  ASSERT_TRUE(selected_pub->wait_for_readers(1, 60s)) << service.output();
  ASSERT_TRUE(pose_sub->wait_for_writers(1, 30s)) << service.output();
  ASSERT_TRUE(feedback_sub->wait_for_writers(1, 30s)) << service.output();
  ASSERT_TRUE(keyframe_sub->wait_for_writers(1, 30s)) << service.output();
  ASSERT_TRUE(map_sub->wait_for_writers(1, 30s)) << service.output();
  // Volatile topics: a Cyclone reader places the first sample only once it has
  // discovered the writer, up to ~1 s after the match (docs/transport.md).
  std::this_thread::sleep_for(1500ms);

  // Lockstep, as the replayer does: the next frame after the pose of this one.
  std::vector<TimeNs> sent_ns;
  std::size_t poses_expected = 0;
  for (std::size_t i = 0; i < input.size(); ++i) {
    msg::SelectedFeatures f = input[i];
    const TimeNs t = now_ns();
    f.trace().stages()[0].stamp_ns(t);  // the "budget" stage: now (stamps are not compared)
    ASSERT_TRUE(selected_pub->publish(f).ok());
    if (!answered[i]) continue;  // the duplicate: no pose expected
    sent_ns.push_back(t);
    ++poses_expected;
    std::unique_lock<std::mutex> lock(in.mutex);
    ASSERT_TRUE(in.cv.wait_for(lock, 30s, [&] { return in.poses.size() >= poses_expected; }))
        << "no RigPose for input " << i << " (frame " << f.trace().frame_seq() << ")\n"
        << service.output();
  }
  {
    // Keyframes and map points were published after their pose.
    std::unique_lock<std::mutex> lock(in.mutex);
    in.cv.wait_for(lock, 10s, [&] {
      return in.keyframes.size() >= want.keyframes.size() && in.maps.size() >= want.maps.size();
    });
  }

  std::lock_guard<std::mutex> lock(in.mutex);
  ASSERT_EQ(in.poses.size(), want.poses.size());
  ASSERT_EQ(in.feedback.size(), want.feedback.size());
  int pose_diffs = 0;
  for (std::size_t k = 0; k < want.poses.size(); ++k) {
    const msg::RigPose& got = in.poses[k];
    if (!same_bits(got, want.poses[k]) && pose_diffs++ < 3)
      ADD_FAILURE() << "frame " << k << ": T_world_rig/covariance differ from the in-process node";
    EXPECT_EQ(unstamped_msg(got), unstamped_msg(want.poses[k])) << "frame " << k;
    EXPECT_EQ(unstamped_msg(in.feedback[k]), unstamped_msg(want.feedback[k])) << "frame " << k;
    EXPECT_EQ(got.state(), msg::TRACKING_METRIC) << "frame " << k;
  }
  EXPECT_EQ(pose_diffs, 0);
  ASSERT_EQ(in.keyframes.size(), want.keyframes.size());
  for (std::size_t k = 0; k < want.keyframes.size(); ++k)
    EXPECT_EQ(unstamped_msg(in.keyframes[k]), unstamped_msg(want.keyframes[k])) << "keyframe " << k;
  ASSERT_EQ(in.maps.size(), want.maps.size());
  for (std::size_t k = 0; k < want.maps.size(); ++k) EXPECT_EQ(in.maps[k], want.maps[k]) << "map update " << k;
  // Feedback of frame k arrived before the pose of frame k.
  for (std::size_t i = 0; i < in.order.size(); ++i) {
    if (in.order[i].first != 'p') continue;
    bool before = false;
    for (std::size_t j = 0; j < i; ++j) before |= in.order[j] == std::make_pair('f', in.order[i].second);
    EXPECT_TRUE(before) << "pose of frame " << in.order[i].second << " before its feedback";
  }
  // Latency (printed, not asserted): publish -> pose received, and publish -> optimiser stage stamp.
  std::vector<double> rtt_ms, stage_ms;
  for (std::size_t k = 0; k < in.poses.size(); ++k) {
    rtt_ms.push_back(1e-6 * static_cast<double>(in.pose_arrival_ns[k] - sent_ns[k]));
    stage_ms.push_back(1e-6 * static_cast<double>(in.poses[k].trace().stages().back().stamp_ns() - sent_ns[k]));
  }
  std::sort(rtt_ms.begin(), rtt_ms.end());
  std::sort(stage_ms.begin(), stage_ms.end());
  std::printf("service (%s): %zu frames, ~%zu obs/frame; publish -> optimiser stage p50 %.2f ms, max %.2f ms; "
              "publish -> pose received p50 %.2f ms, max %.2f ms\n",
              service_vendor.c_str(), in.poses.size(), s.frames[1].observations().size(), stage_ms[stage_ms.size() / 2],
              stage_ms.back(), rtt_ms[rtt_ms.size() / 2], rtt_ms.back());

  // Health: the bad input was counted.
  std::optional<msg::Health> last;
  const auto end = std::chrono::steady_clock::now() + 20s;
  while (std::chrono::steady_clock::now() < end) {
    auto h = health_sub->wait_take(500ms);
    if (!h || h->service().to_string() != "pose_optimiser") continue;
    last = *h;
    if (counter(*h, "frames_out") >= s.frames.size()) break;
  }
  ASSERT_TRUE(last) << service.output();
  EXPECT_EQ(counter(*last, "frames_in"), input.size());
  EXPECT_EQ(counter(*last, "frames_out"), s.frames.size());
  EXPECT_EQ(counter(*last, "duplicate_stamps"), 1u);
  EXPECT_EQ(counter(*last, "rejected_nan_bearing"), 1u);
  EXPECT_EQ(counter(*last, "keyframes"), want.keyframes.size());
  EXPECT_EQ(counter(*last, "frames_dropped"), 0u);
  EXPECT_EQ(counter(*last, "map_points"), rec["map_points"]);
  EXPECT_NE(last->last_error().to_string().find("omnislam/budget/selected"), std::string::npos)
      << last->last_error().to_string();

  service.terminate();
  EXPECT_EQ(service.wait(20s), 0) << service.output();
}

TEST(OptimiserService, FastDdsServiceEqualsInProcess) { run("fastdds", 120); }

TEST(OptimiserService, BadOptionsStopTheServiceNamingTheKey) {
  const std::string config = ::testing::TempDir() + "omnislam_optimiser_bad.yaml";
  std::ofstream(config) << "optimiser:\n  min_tracking_inliers: 0\n";
  Child bad_file({kService, "--optimiser-config", config, "--domain", "122"}, {},
                 ::testing::TempDir() + "omnislam_optimiser_bad1.log");
  EXPECT_EQ(bad_file.wait(30s), 2) << bad_file.output();
  EXPECT_NE(bad_file.output().find("min_tracking_inliers"), std::string::npos) << bad_file.output();
  EXPECT_NE(bad_file.output().find(config), std::string::npos) << bad_file.output();
  Child bad_flag({kService, "--map-snapshot-every", "0", "--domain", "122"}, {},
                 ::testing::TempDir() + "omnislam_optimiser_bad2.log");
  EXPECT_EQ(bad_flag.wait(30s), 2) << bad_flag.output();
  EXPECT_NE(bad_flag.output().find("optimiser.map_snapshot_every"), std::string::npos) << bad_flag.output();
}
TEST(OptimiserService, CycloneServiceEqualsInProcessAcrossVendors) { run("cyclone", 121); }

// The state file at start (docs/pose-optimiser.md, "Restart"): damaged, or
// another session's, it is named with the reason and the service starts a
// new trajectory (here it then waits 1 s for a calibration that never comes: exit 1).
TEST(OptimiserService, ADamagedOrForeignStateFileIsNamedAndTheServiceStartsFresh) {
  const std::string state = ::testing::TempDir() + "omnislam_optimiser_damaged.state";
  std::ofstream(state) << "omnislam-pose-optimiser-state 1\nwritten_unix_ns 12x\n";
  Child damaged({kService, "--state-file", state, "--calibration-timeout-s", "1", "--domain", "122"}, {},
                ::testing::TempDir() + "omnislam_optimiser_state1.log");
  EXPECT_EQ(damaged.wait(30s), 1) << damaged.output();
  EXPECT_NE(damaged.output().find(state + ": line 2: 'written_unix_ns': unexpected 'x' after the values; starting a "
                                  "new trajectory"),
            std::string::npos)
      << damaged.output();
  optimiser::ResumeState foreign;
  foreign.written_unix_ns = now_ns();
  foreign.session = "ppid-1-1";
  ASSERT_TRUE(optimiser::write_resume_state(state, foreign).ok());
  Child other({kService, "--state-file", state, "--calibration-timeout-s", "1", "--domain", "122"}, {},
              ::testing::TempDir() + "omnislam_optimiser_state2.log");
  EXPECT_EQ(other.wait(30s), 1) << other.output();
  EXPECT_NE(other.output().find(state + ": not continued: written by session 'ppid-1-1'"), std::string::npos)
      << other.output();
  Child bad_session({kService, "--session", "a b", "--domain", "122"}, {},
                    ::testing::TempDir() + "omnislam_optimiser_state3.log");
  EXPECT_EQ(bad_session.wait(30s), 2) << bad_session.output();
  EXPECT_NE(bad_session.output().find("--session: 'a b' must not contain whitespace"), std::string::npos)
      << bad_session.output();
  std::filesystem::remove(state);
}

// The lockstep replayer acknowledges frames on the service's RigPose
// (trace.frame_seq): with a stand-in budget manager that answers every
// replayed frame with a SelectedFeatures carrying its trace, no frame times out.
TEST(OptimiserService, LockstepReplayerAcknowledgesOnTheServicesPoses) {
  constexpr int kDomain = 122;
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(::testing::TempDir()) / "omnislam_optimiser_lockstep";
  fs::remove_all(dir);
  fs::create_directories(dir);
  omnislam::testing::FolderSpec spec;
  spec.cameras = 2;
  spec.frames = 6;
  spec.scans = 0;
  omnislam::testing::write_euroc_folder(dir / "source", spec);

  Child service({kService, "--config", kDeploy + "/transport-loopback-cyclone.yaml", "--domain",
                 std::to_string(kDomain), "--calibration-timeout-s", "60"},
                {}, (dir / "service.log").string());
  ASSERT_TRUE(service.started());
  auto part = must(transport::create_participant(fixtures::loopback_config(transport::Backend::FastDds, kDomain)));
  auto selected_pub = must(Publisher<msg::SelectedFeatures>::create(*part, topics::kSelectedFeatures, "state"));
  std::mutex m;
  std::vector<msg::Trace> frames;  // one per replayed frame (camera 0's image trace)
  Subscriber<msg::Image>::Options io;
  io.on_message = [&](msg::Image&& im) {
    if (im.camera_index() != 0) return;
    std::lock_guard<std::mutex> lock(m);
    frames.push_back(im.trace());
  };
  auto cam0 = must(Subscriber<msg::Image>::create(*part, topics::camera_image(0), "stream", io));
  auto cam1 = must(Subscriber<msg::Image>::create(*part, topics::camera_image(1), "stream", io));
  std::atomic<bool> done{false};
  std::thread budget([&] {  // the stand-in budget manager
    // The service subscribes once it has the calibration (from the replayer);
    // a volatile reader may miss a sample sent right after the match.
    if (!selected_pub->wait_for_readers(1, 60s)) return;
    std::this_thread::sleep_for(1500ms);
    std::size_t next = 0;
    while (!done) {
      std::optional<msg::Trace> t;
      {
        std::lock_guard<std::mutex> lock(m);
        if (next < frames.size()) t = frames[next];
      }
      if (!t) {
        std::this_thread::sleep_for(2ms);
        continue;
      }
      msg::SelectedFeatures sf;
      sf.trace(*t);
      msg::add_stage(sf.trace(), "budget");
      sf.num_cameras_in_frame(2);
      (void)selected_pub->publish(sf);
      ++next;
    }
  });
  // The service subscribes once it has the calibration, which the replayer publishes first.
  Child replayer({kReplayer, (dir / "source").string(), "--lockstep", "--ack-source", "pose", "--ack-timeout", "10",
                  "--wait-timeout", "30", "--progress", "0", "--config", kDeploy + "/transport-loopback-fastdds.yaml",
                  "--domain", std::to_string(kDomain)},
                 {}, (dir / "replayer.log").string());
  ASSERT_TRUE(replayer.started());
  const int rc = replayer.wait(180s);
  done = true;
  budget.join();
  EXPECT_EQ(rc, 0) << replayer.output();
  const std::string out = replayer.output();
  EXPECT_NE(out.find("done: 6 frames"), std::string::npos) << out;
  EXPECT_NE(out.find(" 0 ack timeouts"), std::string::npos) << out << "\n--- service:\n" << service.output();
  {
    std::lock_guard<std::mutex> lock(m);
    EXPECT_EQ(frames.size(), 6u);
  }
  service.terminate();
  EXPECT_EQ(service.wait(20s), 0) << service.output();
}

}  // namespace
}  // namespace omnislam::optimiser
