// The two ways into a running system (docs/deploy.md, README "Joining from
// an outside program"), each with the whole pipeline launched as processes:
//
// - The default profile: `omnislam-launch deploy/launch/pipeline.yaml` and
//   `omnislam status` / `topic list` / `pose`, all with no transport options,
//   are one system (realtime.yaml too) (both read deploy/transport-loopback-fastdds.yaml). A
//   stock Cyclone program with vendor defaults does not see that system (UDP
//   on 127.0.0.1, unicast discovery): the control for the second case.
// - The network profile (deploy/transport-network-fastdds.yaml, the vendors'
//   standard discovery): a plain C Cyclone program built from idl/ with
//   idlc (tools/dds-probe/c_client/pose_follower.c, not our transport) with
//   CYCLONEDDS_URI unset receives every pose, bit for bit what the recorder
//   wrote, on the same host and from another host of the network; and every
//   contract type (6 MB images) reaches a participant of either vendor with
//   no DDS configuration.
//
// Only the domain comes from the environment (OMNISLAM_DOMAIN_ID, a domain of
// this test's own); every other transport variable is removed from the
// children's environment (`env -u`), so "no options" means vendor and
// built-in defaults. The network case runs in network namespaces created by
// the test (lo plus a veth link with multicast and a default route, like a
// host on a network), so it does not depend on this machine's interfaces or
// routes; it needs root (CAP_NET_ADMIN) and iproute2 and fails saying so
// where it cannot create them.
#include <gtest/gtest.h>

#include <atomic>
#include <fstream>
#include <sstream>
#include <thread>

#include "tests/deploy/netns.hpp"
#include "tests/integration/pipeline_fixture.hpp"

namespace omnislam::integration {
namespace {

using namespace std::chrono_literals;

std::string tmp(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("omnislam_profiles_" + name)).string();
}

/// A 1 s ladybug5 sequence (10 frames of 6 cameras + LiDAR), rendered once.
const std::string& sequence() {
  static const std::string dir = simulate(tmp("seq_ladybug5"), 1.0, 11);
  return dir;
}

/// `command` with no DDS settings from this environment but the domain.
std::vector<std::string> with_defaults(int domain, std::vector<std::string> command) {
  std::vector<std::string> argv = {"/usr/bin/env"};
  for (const char* v : {"CYCLONEDDS_URI", "FASTRTPS_DEFAULT_PROFILES_FILE", "FASTDDS_DEFAULT_PROFILES_FILE",
                        "OMNISLAM_TRANSPORT_CONFIG", "OMNISLAM_DDS", "OMNISLAM_FASTDDS_PROFILES",
                        "OMNISLAM_FASTDDS_PROFILE", "OMNISLAM_CYCLONEDDS_CONFIG", "OMNISLAM_QOS_PROFILES"}) {
    argv.push_back("-u");
    argv.push_back(v);
  }
  argv.push_back("OMNISLAM_DOMAIN_ID=" + std::to_string(domain));
  argv.insert(argv.end(), command.begin(), command.end());
  return argv;
}

std::vector<std::string> launch_command(const std::string& tag, std::vector<std::string> extra = {}) {
  std::vector<std::string> cmd = {OMNISLAM_LAUNCH, kDeploy + "/launch/pipeline.yaml", "--dataset", sequence(),
                                  "--set", "recording=" + tmp(tag + ".mcap"), "--status-every", "0",
                                  "--log-dir", tmp(tag + "_logs")};
  for (auto& e : extra) cmd.push_back(std::move(e));
  return cmd;
}

/// The pose lines of pose_follower --print, by frame_seq.
std::map<std::uint64_t, PoseRecord> follower_poses(const std::string& output) {
  std::istringstream lines(output);
  std::map<std::uint64_t, PoseRecord> poses;
  for (std::string line; std::getline(lines, line);) {
    std::istringstream l(line);
    PoseRecord r;
    if (!(l >> r.frame_seq >> r.exposure_ns >> r.state >> r.t[0] >> r.t[1] >> r.t[2] >> r.q[1] >> r.q[2] >> r.q[3] >>
          r.q[0] >> r.num_inliers))
      continue;  // its summary line
    poses[r.frame_seq] = r;
  }
  return poses;
}

TEST(DefaultProfile, TheCliWithNoOptionsSeesAPipelineLaunchedWithNoOptions) {
  const int frames = frame_count(sequence());
  ASSERT_GT(frames, 0) << sequence();
  const int domain = 151;
  std::filesystem::remove(tmp("default.mcap"));
  // Clients first: status and pose follow the system from its start.
  Child status(with_defaults(domain, {OMNISLAM_CLI, "status", "--follow"}), {}, tmp("default_status.txt"));
  Child pose(with_defaults(domain, {OMNISLAM_CLI, "pose", "-n", std::to_string(frames), "--timeout", "300"}), {},
             tmp("default_pose.txt"));
  // Control: a stock Cyclone program (vendor defaults) does not see this system.
  Child stock(with_defaults(domain, {OMNISLAM_POSE_FOLLOWER, topics::kRigPose, std::to_string(frames), "300", "--print"}),
              {}, tmp("default_stock.txt"));
  ASSERT_TRUE(status.started() && pose.started() && stock.started());
  std::this_thread::sleep_for(1s);
  Child launch(with_defaults(domain, launch_command("default")), {}, tmp("default_launch.log"));
  ASSERT_TRUE(launch.started());
  const int launch_code = launch.wait(400s);
  const int pose_code = pose.wait(60s);
  // `status --follow` prints its table once a second: let it print once more
  // after every service has gone. A 10-frame replay can start and end
  // between two tables (the replayer starts last and lives ~1.5 s: seen
  // missing from the table once in CI, 2026-12-17); its Health is in the
  // client's table by now (the launch has waited for it to stop, and a
  // stopping reporter keeps its participant until its readers matched and
  // acknowledged its last Health: docs/transport.md "Health of a stopping
  // service", tests/transport/test_short_lived.cpp).
  std::this_thread::sleep_for(1500ms);
  status.terminate();
  status.wait(20s);
  stock.terminate();
  stock.wait(20s);

  ASSERT_EQ(launch_code, 0) << launch.output();
  EXPECT_EQ(pose_code, 0) << "omnislam pose -n " << frames << " (no options):\n" << pose.output();
  std::istringstream pose_lines(pose.output());
  int pose_count = 0;
  for (std::string line; std::getline(pose_lines, line);) pose_count += line.find(" inliers ") != std::string::npos;
  EXPECT_EQ(pose_count, frames) << pose.output();
  for (const std::string service : {"record", "tracker0", "tracker5", "depth_registration", "budget_manager",
                                    "pose_optimiser", "sensor_replayer"})  // Health names
    EXPECT_NE(status.output().find(service + " "), std::string::npos)
        << "omnislam status (no options) never showed " << service << ":\n" << status.output();
  EXPECT_EQ(recorded_poses(tmp("default.mcap")).size(), static_cast<std::size_t>(frames)) << launch.output();
  EXPECT_TRUE(follower_poses(stock.output()).empty())
      << "a vendor-default Cyclone program received poses of the loopback (default) profile:\n" << stock.output();
}

// `topic list` needs the system running while it listens: the real-time
// launch file (also without a profile of its own) at 0.2 x the capture rate
// keeps the 10 frames on the network for 5 s of wall time plus drain_s.
TEST(DefaultProfile, TopicListWithNoOptionsListsTheTopicsOfALiveSystemLaunchedWithNone) {
  const int domain = 154;
  Child launch(with_defaults(domain, {OMNISLAM_LAUNCH, kDeploy + "/launch/realtime.yaml", "--dataset", sequence(),
                                      "--set", "recording=" + tmp("live.mcap"), "--set", "speed=0.2", "--set",
                                      "drain_s=3", "--status-every", "0", "--log-dir", tmp("live_logs")}),
               {}, tmp("live_launch.log"));
  ASSERT_TRUE(launch.started());
  std::string listed;
  bool listed_all = false;
  for (int attempt = 0; attempt < 40 && !listed_all; ++attempt) {  // a failing case gives up after ~1.5 min
    Child list(with_defaults(domain, {OMNISLAM_CLI, "topic", "list", "--wait", "1"}), {}, tmp("live_list.txt"));
    list.wait(30s);
    listed = list.output();
    listed_all = listed.find(topics::kRigPose) != std::string::npos &&
                 listed.find("omnislam/cam/0/image") != std::string::npos &&
                 listed.find(topics::kHealth) != std::string::npos;
  }
  EXPECT_EQ(launch.wait(400s), 0) << launch.output();
  EXPECT_TRUE(listed_all) << "omnislam topic list (no options) never listed the pose, image and health topics "
                             "while the system ran; last output:\n" << listed;
}

TEST(NetworkProfile, AStockCycloneCProgramReceivesThePosesOfAPipelineLaunchedWithIt) {
  fixtures::NetnsPair ns;
  ASSERT_TRUE(ns.ok()) << "this test builds a small network (two namespaces joined by a veth link with "
                          "multicast) and needs root / CAP_NET_ADMIN and iproute2: "
                       << ns.error();
  ASSERT_EQ(ns.add_default_routes(), "");
  // The profile's requirement, as on any host: a route for the SPDP multicast group.
  ASSERT_EQ(ns.ip_in_a({"route", "get", "239.255.0.1"}), "") << "no multicast route in the test's namespace";
  const int frames = frame_count(sequence());
  ASSERT_GT(frames, 0) << sequence();
  const int domain = 152;
  const std::string recording = tmp("network.mcap");
  std::filesystem::remove(recording);
  const std::vector<std::string> follow = {OMNISLAM_POSE_FOLLOWER, topics::kRigPose, std::to_string(frames), "300",
                                           "--print"};
  // The plain C client on the pipeline's host (namespace a) and on another
  // host of the network (namespace b), both with Cyclone's own defaults.
  Child same_host(ns.in_a(with_defaults(domain, follow)), {}, tmp("network_follower_a.txt"));
  Child other_host(ns.in_b(with_defaults(domain, follow)), {}, tmp("network_follower_b.txt"));
  ASSERT_TRUE(same_host.started() && other_host.started());
  std::this_thread::sleep_for(1s);
  Child launch(ns.in_a(with_defaults(domain, launch_command("network", {"--config", kDeploy + "/transport-network-fastdds.yaml"}))),
               {}, tmp("network_launch.log"));
  const int launch_code = launch.wait(400s);
  const int same_code = same_host.wait(60s);
  const int other_code = other_host.wait(60s);
  ASSERT_EQ(launch_code, 0) << launch.output();
  const auto recorded = recorded_poses(recording);
  ASSERT_EQ(recorded.size(), static_cast<std::size_t>(frames)) << launch.output();
  EXPECT_EQ(same_code, 0) << "C client, same host:\n" << same_host.output();
  EXPECT_EQ(other_code, 0) << "C client, other host:\n" << other_host.output();
  // %.17g round-trips every double: the C clients decoded exactly what was recorded.
  EXPECT_EQ(compare_exactly(recorded, follower_poses(same_host.output()), "C client (Cyclone defaults), same host"), 0);
  EXPECT_EQ(compare_exactly(recorded, follower_poses(other_host.output()), "C client (Cyclone defaults), other host"),
            0);
}

// Beyond poses: every contract type, 6 MB images included, from a publisher
// on the network profile to a subscriber that has no DDS configuration at all
// (a transport: section naming only the vendor, no XML, CYCLONEDDS_URI
// unset): Cyclone and Fast DDS on another host, Fast DDS on the same host.
// (Fast DDS only meets the other host when its participant was created after
// the link had carrier: NetnsPair waits for it; docs/deploy.md.)
TEST(NetworkProfile, EveryTypeReachesParticipantsWithVendorDefaults) {
  fixtures::NetnsPair ns;
  ASSERT_TRUE(ns.ok()) << "this test builds a small network (two namespaces joined by a veth link with "
                          "multicast) and needs root / CAP_NET_ADMIN and iproute2: "
                       << ns.error();
  ASSERT_EQ(ns.add_default_routes(), "");
  const int domain = 153;
  const std::vector<std::pair<std::string, bool>> cases = {{"fastdds", false}, {"fastdds", true}, {"cyclone", true}};
  for (const auto& [vendor_name, other_host] : cases) {
    const char* vendor = vendor_name.c_str();
    const std::string vendor_defaults = tmp(std::string("vendor_defaults_") + vendor + ".yaml");
    std::ofstream(vendor_defaults) << "transport:\n  backend: " << vendor << "\n";
    const std::vector<std::string> common = {"--domain", std::to_string(domain), "--count", "3", "--timeout", "60",
                                             "--image-bytes", "6000000"};
    auto probe = [&](const char* mode, const std::string& config) {
      std::vector<std::string> a = {OMNISLAM_PROBE, mode, "--config", config};
      a.insert(a.end(), common.begin(), common.end());
      return with_defaults(domain, a);
    };
    auto sub_argv = probe("subscribe", vendor_defaults);
    Child subscriber(other_host ? ns.in_b(sub_argv) : ns.in_a(sub_argv), {},
                     tmp(std::string("probe_sub_") + vendor + (other_host ? "_b" : "_a") + ".txt"));
    Child publisher(ns.in_a(probe("publish", kDeploy + "/transport-network-fastdds.yaml")), {},
                    tmp(std::string("probe_pub_") + vendor + (other_host ? "_b" : "_a") + ".txt"));
    const int sub_code = subscriber.wait(120s);
    publisher.terminate();  // it serves late joiners until told to stop
    publisher.wait(20s);
    EXPECT_EQ(sub_code, 0) << "network profile (Fast DDS) -> " << vendor << " with vendor defaults on "
                           << (other_host ? "another host" : "the same host") << "\nsubscriber:\n"
                           << subscriber.output() << "\npublisher:\n" << publisher.output();
    std::filesystem::remove(vendor_defaults);
  }
}

}  // namespace
}  // namespace omnislam::integration
