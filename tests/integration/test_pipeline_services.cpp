// Service level: the whole pipeline, every service its own process over DDS
// (deploy/launch/pipeline.yaml through omnislam-launch, lockstep replay),
// must give exactly the poses of the in-process pipeline (services/pipeline)
// on the same data, for both DDS backends; a plain C Cyclone client built
// from idl/ follows the poses the Fast DDS services publish; and a service
// killed with SIGKILL in the middle is restarted by the supervisor and the
// pipeline resumes (the test reports the frames lost).
#include <signal.h>

#include <fstream>
#include <sstream>
#include <thread>

#include "common/transport/typed.hpp"
#include "tests/integration/pipeline_fixture.hpp"
#include "tests/transport/loopback.hpp"

namespace omnislam::integration {
namespace {

using namespace std::chrono_literals;

std::string tmp(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("omnislam_integration_" + name)).string();
}

/// A 2 s ladybug5 sequence (20 frames of 6 cameras + LiDAR), rendered once.
const std::string& sequence() {
  static const std::string dir = simulate(tmp("seq_ladybug5"), 2.0, 7);
  return dir;
}

StageDigests& reference_stages() {
  static StageDigests d;
  return d;
}
const std::map<std::uint64_t, PoseRecord>& reference() {
  static const std::map<std::uint64_t, PoseRecord> ref = reference_poses(sequence(), true, &reference_stages());
  return ref;
}
std::string where_they_part(const std::string& recording) {
  return "first differences by stage:\n" + first_differences(reference_stages(), recorded_digests(recording));
}

struct LaunchRun {
  int code = 0;
  std::string output;
  std::string recording;
};

LaunchRun launch_pipeline(const std::string& vendor, int domain, const std::string& tag,
                          std::vector<std::string> extra = {}) {
  LaunchRun run;
  run.recording = tmp(tag + ".mcap");
  std::filesystem::remove(run.recording);
  std::vector<std::string> cmd = {OMNISLAM_LAUNCH, kDeploy + "/launch/pipeline.yaml", "--dataset", sequence(),
                                  "--set", "recording=" + run.recording, "--status-every", "0",
                                  "--log-dir", tmp(tag + "_logs")};
  for (auto& e : extra) cmd.push_back(std::move(e));
  Child launch(cmd, {"OMNISLAM_DDS=" + vendor, "OMNISLAM_DOMAIN_ID=" + std::to_string(domain)}, tmp(tag + ".log"));
  run.code = launch.wait(300s);
  run.output = launch.output();
  return run;
}

TEST(PipelineServices, FastDdsServicesGiveExactlyTheInProcessPosesAndACycloneCClientFollowsThem) {
  ASSERT_FALSE(reference().empty());
  const int domain = 131;
  // The third-party client: C, Cyclone, types from idlc, joined before the run.
  Child follower({OMNISLAM_POSE_FOLLOWER, topics::kRigPose, std::to_string(reference().size()), "240", "--print"},
                 {"OMNISLAM_DOMAIN_ID=" + std::to_string(domain),
                  "CYCLONEDDS_URI=file://" + kDeploy + "/cyclonedds/loopback.xml"},
                 tmp("c_follower.txt"));
  ASSERT_TRUE(follower.started());
  std::this_thread::sleep_for(1s);
  const LaunchRun run = launch_pipeline("fastdds", domain, "fastdds");
  ASSERT_EQ(run.code, 0) << run.output;
  EXPECT_NE(run.output.find(" 0 ack timeouts"), std::string::npos) << run.output;
  const auto got = recorded_poses(run.recording);
  EXPECT_EQ(compare_exactly(reference(), got, "Fast DDS services"), 0) << where_they_part(run.recording);

  ASSERT_EQ(follower.wait(60s), 0) << follower.output();
  std::istringstream lines(follower.output());
  std::map<std::uint64_t, PoseRecord> c_poses;
  for (std::string line; std::getline(lines, line);) {
    std::istringstream l(line);
    PoseRecord r;
    if (!(l >> r.frame_seq >> r.exposure_ns >> r.state >> r.t[0] >> r.t[1] >> r.t[2] >> r.q[1] >> r.q[2] >> r.q[3] >>
          r.q[0] >> r.num_inliers))
      continue;  // its summary line
    c_poses[r.frame_seq] = r;
  }
  // %.17g round-trips every double: the C client decoded the same values.
  EXPECT_EQ(compare_exactly(reference(), c_poses, "C client (Cyclone, idlc)"), 0);
}

TEST(PipelineServices, CycloneServicesGiveExactlyTheInProcessPoses) {
  ASSERT_FALSE(reference().empty());
  const LaunchRun run = launch_pipeline("cyclone", 132, "cyclone");
  ASSERT_EQ(run.code, 0) << run.output;
  EXPECT_NE(run.output.find(" 0 ack timeouts"), std::string::npos) << run.output;
  EXPECT_EQ(compare_exactly(reference(), recorded_poses(run.recording), "Cyclone services"), 0)
      << where_they_part(run.recording);
}

// kill -9 of the pose optimiser after a few frames: the launcher restarts
// it (on-failure, back-off), the lockstep replay times out on the frame in
// flight and goes on, the restarted optimiser picks up the calibration
// (transient local) and tracks again. Reported: frames without a pose.
TEST(PipelineServices, AKilledOptimiserIsRestartedAndThePipelineResumes) {
  ASSERT_FALSE(reference().empty());
  const int domain = 133;
  auto part = transport::create_participant(fixtures::loopback_config(transport::Backend::FastDds, domain));
  ASSERT_TRUE(part.ok()) << part.message();
  std::atomic<long> optimiser_pid{0};
  std::atomic<int> poses{0};
  typename transport::Subscriber<msg::Health>::Options ho;
  ho.on_message = [&](msg::Health&& h) {
    if (h.service().to_string() == "pose_optimiser" && optimiser_pid == 0) optimiser_pid = static_cast<long>(h.pid());
  };
  auto health = transport::Subscriber<msg::Health>::create(**part, topics::kHealth, "health", ho);
  typename transport::Subscriber<msg::RigPose>::Options po;
  po.on_message = [&](msg::RigPose&&) { ++poses; };
  auto pose_sub = transport::Subscriber<msg::RigPose>::create(**part, topics::kRigPose, "state", po);
  ASSERT_TRUE(health.ok() && pose_sub.ok());

  std::thread killer([&] {
    const auto end = std::chrono::steady_clock::now() + 120s;
    while (poses < 6 && std::chrono::steady_clock::now() < end) std::this_thread::sleep_for(5ms);
    if (optimiser_pid > 0) ::kill(static_cast<pid_t>(optimiser_pid.load()), SIGKILL);
  });
  const LaunchRun run = launch_pipeline("fastdds", domain, "kill", {"--set", "ack_timeout=3"});
  killer.join();
  ASSERT_GT(optimiser_pid.load(), 0) << "no Health from pose_optimiser\n" << run.output;
  ASSERT_EQ(run.code, 0) << run.output;
  EXPECT_NE(run.output.find("; restart 1/"), std::string::npos) << run.output;
  const auto got = recorded_poses(run.recording);
  const std::size_t total = reference().size();
  std::size_t lost = 0;
  for (const auto& [k, ref] : reference()) lost += got.count(k) == 0;
  std::printf("kill -9 of the pose optimiser after 6 poses: %zu of %zu frames without a pose\n", lost, total);
  RecordProperty("frames_lost", static_cast<int>(lost));
  // It resumed: the last frames have poses again, from a tracking optimiser.
  ASSERT_TRUE(got.count(reference().rbegin()->first)) << run.output;
  EXPECT_EQ(got.at(reference().rbegin()->first).state, static_cast<int>(msg::TRACKING_METRIC));
  EXPECT_LT(lost, total / 2);
}

}  // namespace
}  // namespace omnislam::integration
