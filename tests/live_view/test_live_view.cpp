// The live bridge during a short lockstep replay (deploy/launch/pipeline.yaml
// through omnislam-launch, as tests/integration runs it), read by
// independent clients:
// - Foxglove's @foxglove/ws-protocol client (Node, client/ws_client.js) lists
//   the channels, subscribes to all, decodes the CDR ones with
//   @foxglove/omgidl-serialization from the advertised IDL and checks the
//   JSON ones against Foxglove's published JSON Schemas; its RigPoses (and
//   live/pose values) must be exactly the poses the recorder wrote;
// - meanwhile a client that subscribes to everything and never reads: the
//   bridge drops its messages (counted), the reading client still gets every
//   pose and the pipeline still delivers every pose (counts, not time);
// - the built-in page in headless Chromium (client/page_check.js): the
//   trajectory and every camera panel update; a screenshot is saved in the
//   build folder.
// DDS domains 220 and 221.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <thread>

#include <nlohmann/json.hpp>

#include "common/core/subprocess.hpp"
#include "common/mcap/reader.hpp"
#include "common/msg/cdr.hpp"
#include "common/msg/messages.hpp"
#include "tests/integration/pipeline_fixture.hpp"
#include "tests/live_view/stalled_client.hpp"

namespace omnislam {
namespace {

using namespace std::chrono_literals;
using nlohmann::json;

std::string tmp(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("omnislam_live_view_" + name)).string();
}

/// A 2 s ladybug5 x0.25 sequence with LiDAR (20 frames of 6 cameras), rendered once.
const std::string& sequence() {
  static const std::string dir = integration::simulate(tmp("seq_ladybug5"), 2.0, 7);
  return dir;
}

struct Bridge {
  std::unique_ptr<Child> child;
  int port = 0;
};
Bridge start_bridge(int domain, const std::string& tag, std::vector<std::string> extra) {
  Bridge b;
  std::vector<std::string> cmd = {OMNISLAM_LIVE_BRIDGE, "--port", "0", "--log-level", "info"};
  for (auto& e : extra) cmd.push_back(std::move(e));
  b.child = std::make_unique<Child>(cmd, std::vector<std::string>{"OMNISLAM_DOMAIN_ID=" + std::to_string(domain)},
                                    tmp(tag + "_bridge.log"));
  const auto port = wait_for_output(*b.child, "live view: http://127\\.0\\.0\\.1:([0-9]+)/", 30s);
  if (port) b.port = std::stoi(*port);
  return b;
}

struct LaunchRun {
  int code = 0;
  std::string output, recording;
};
LaunchRun launch_pipeline(int domain, const std::string& tag) {
  LaunchRun run;
  run.recording = tmp(tag + ".mcap");
  std::filesystem::remove(run.recording);
  Child launch({OMNISLAM_LAUNCH, std::string(OMNISLAM_DEPLOY_DIR) + "/launch/pipeline.yaml", "--dataset", sequence(),
                "--set", "recording=" + run.recording, "--status-every", "0", "--log-dir", tmp(tag + "_logs")},
               {"OMNISLAM_DOMAIN_ID=" + std::to_string(domain)}, tmp(tag + "_launch.log"));
  run.code = launch.wait(300s);
  run.output = launch.output();
  return run;
}

std::uint64_t dropped_from(const std::string& bridge_output) {
  std::smatch m;
  if (std::regex_search(bridge_output, m, std::regex("messages sent, ([0-9]+) dropped"))) return std::stoull(m[1]);
  return 0;
}

TEST(LiveView, FoxgloveClientDecodesExactlyTheRecordedPosesWhileAClientThatNeverReadsIsDropped) {
  const int domain = 220;
  const int frames = integration::frame_count(sequence());
  ASSERT_GE(frames, 10);
  // The raw images too, so the stalled client has far more than its queue to lose.
  Bridge bridge = start_bridge(domain, "ws", {"--max-rate-hz", "0", "--client-queue", "32", "--topics",
                                              "omnislam/rig/calibration", "omnislam/rig/pose", "omnislam/map/points",
                                              "omnislam/budget/selected", "omnislam/cam/<i>/features",
                                              "omnislam/cam/<i>/image", "omnislam/health", "omnislam/replay/ack"});
  ASSERT_GT(bridge.port, 0) << bridge.child->output();
  const std::string url = "ws://127.0.0.1:" + std::to_string(bridge.port);
  const std::string out_json = tmp("ws_client.json");
  std::filesystem::remove(out_json);
  Child node({OMNISLAM_NODE, std::string(OMNISLAM_LIVE_CLIENT_DIR) + "/ws_client.js", url, out_json, "--poses",
              std::to_string(frames), "--timeout", "240"},
             {}, tmp("ws_client.log"));
  ASSERT_TRUE(wait_for_output(node, "ws_client: subscribed to [0-9]+ channels", 60s)) << node.output();

  live::StalledClient stalled(bridge.port);
  ASSERT_TRUE(stalled.error().empty()) << stalled.error();
  EXPECT_NE(stalled.handshake().find(" 101 "), std::string::npos) << stalled.handshake();
  EXPECT_NE(stalled.handshake().find("foxglove.websocket.v1"), std::string::npos) << stalled.handshake();

  LaunchRun run;
  std::thread pipeline([&] { run = launch_pipeline(domain, "ws"); });
  // Camera channels appear once the calibration is in: then subscribe to all, and read no more.
  const auto ids = stalled.read_channels_until("omnislam/cam/0/image", 120s);
  EXPECT_TRUE(stalled.error().empty()) << stalled.error();
  stalled.subscribe_all();
  pipeline.join();

  ASSERT_EQ(run.code, 0) << run.output;
  EXPECT_NE(run.output.find(" 0 ack timeouts"), std::string::npos) << run.output;
  const auto recorded = integration::recorded_poses(run.recording);
  EXPECT_EQ(static_cast<int>(recorded.size()), frames) << "the pipeline delivered every pose despite the stalled client";

  // The client ends 1 s after its last pose; if it has not, it says what it is missing on SIGTERM.
  if (!wait_for_output(node, "ws_client: [0-9]+ of [0-9]+ poses", 60s)) {
    ADD_FAILURE() << "the Node client had not ended 60 s after the pipeline";
    node.terminate();
  }
  const int node_code = node.wait(10s);
  ASSERT_EQ(node_code, 0) << node.output() << "\nbridge:\n" << bridge.child->output();
  std::ifstream in(out_json);
  const json got = json::parse(in, nullptr, false);
  ASSERT_FALSE(got.is_discarded()) << "no result from the Node client: " << node.output();
  EXPECT_TRUE(got["complete"].get<bool>());
  EXPECT_EQ(got["server"]["op"], "serverInfo");
  EXPECT_TRUE(got["schema_errors"].empty()) << got["schema_errors"].dump(1);
  EXPECT_TRUE(got["decode_errors"].empty()) << got["decode_errors"].dump(1);
  EXPECT_TRUE(got["status"].empty()) << got["status"].dump(1);
  // Channel list: our topics with their IDL, the converted ones with Foxglove's schema names.
  std::map<std::string, std::pair<std::string, std::string>> channels;
  for (const auto& c : got["channels"])
    channels[c["topic"]] = {c["schemaName"].get<std::string>(), c["schemaEncoding"].get<std::string>()};
  const std::map<std::string, std::string> expected_schema = {
      {"omnislam/rig/pose", "omnislam::msg::RigPose"},      {"omnislam/cam/5/image", "omnislam::msg::Image"},
      {"live/pose", "foxglove.PoseInFrame"},                {"live/trajectory", "foxglove.PosesInFrame"},
      {"live/tf", "foxglove.FrameTransform"},               {"live/tf/cameras", "foxglove.FrameTransforms"},
      {"live/map", "foxglove.PointCloud"},                  {"live/cam/5/image", "foxglove.CompressedImage"},
      {"live/cam/5/features", "foxglove.ImageAnnotations"}};
  for (const auto& [topic, schema] : expected_schema) {
    ASSERT_TRUE(channels.count(topic)) << topic << " not advertised";
    EXPECT_EQ(channels[topic].first, schema) << topic;
    EXPECT_EQ(channels[topic].second, topic.rfind("live/", 0) == 0 ? "jsonschema" : "omgidl") << topic;
  }
  EXPECT_EQ(got["unsubscribed_topic"], "omnislam/replay/ack");
  EXPECT_EQ(got["after_unsubscribe"].get<int>(), 0) << "messages kept coming after the unsubscribe";

  // Every pose the recorder wrote, decoded by the independent client: the same values, bit for bit.
  // The client's q is x y z w, PoseRecord's w x y z.
  std::map<std::uint64_t, integration::PoseRecord> client;
  for (const auto& p : got["poses"]) {
    integration::PoseRecord x;
    x.frame_seq = std::stoull(p["frame_seq"].get<std::string>());
    x.exposure_ns = std::stoll(p["exposure_ns"].get<std::string>());
    x.state = p["state"].get<int>();
    for (int i = 0; i < 3; ++i) x.t[i] = p["t"][i].get<double>();
    for (int i = 0; i < 4; ++i) x.q[(i + 1) % 4] = p["q"][i].get<double>();
    x.num_inliers = p["num_inliers"].get<std::uint32_t>();
    client[x.frame_seq] = x;
  }
  EXPECT_EQ(client.size(), recorded.size());
  EXPECT_EQ(integration::compare_exactly(recorded, client, "the Foxglove client's poses"), 0);
  // live/pose (foxglove.PoseInFrame, JSON) carries the same values for every usable pose.
  std::map<std::int64_t, const integration::PoseRecord*> by_exposure;
  for (const auto& [k, p] : recorded) by_exposure[p.exposure_ns] = &p;
  int live_checked = 0;
  for (const auto& p : got["live_poses"]) {
    const std::int64_t stamp = p["sec"].get<std::int64_t>() * 1000000000 + p["nsec"].get<std::int64_t>();
    auto it = by_exposure.find(stamp);
    ASSERT_NE(it, by_exposure.end()) << "live/pose at " << stamp << " matches no recorded pose";
    for (int i = 0; i < 3; ++i) EXPECT_EQ(p["t"][i].get<double>(), it->second->t[i]);
    for (int i = 0; i < 4; ++i) EXPECT_EQ(p["q"][i].get<double>(), it->second->q[(i + 1) % 4]);  // x y z w
    EXPECT_EQ(p["frame_id"], "world");
    ++live_checked;
  }
  EXPECT_GE(live_checked, frames / 2);

  bridge.child->terminate();
  ASSERT_EQ(bridge.child->wait(30s), 0) << bridge.child->output();
  const std::uint64_t dropped = dropped_from(bridge.child->output());
  EXPECT_GT(dropped, 0u) << "the stalled client (subscribed to " << ids.size()
                         << " channels) lost nothing?\n" << bridge.child->output();
  std::printf("live view: %d poses compared, %d live/pose values, %llu messages dropped for the stalled client\n",
              static_cast<int>(recorded.size()), live_checked, static_cast<unsigned long long>(dropped));
}

TEST(LiveView, BuiltInPageShowsTheTrajectoryAndCameraPanelsUpdatingInHeadlessChromium) {
  const int domain = 221;
  Bridge bridge = start_bridge(domain, "page", {});
  ASSERT_GT(bridge.port, 0) << bridge.child->output();
  const std::string shot = std::string(OMNISLAM_LIVE_OUT_DIR) + "/live_view_page.png";
  const std::string out_json = tmp("page.json");
  std::filesystem::remove(shot);
  Child page({OMNISLAM_NODE, std::string(OMNISLAM_LIVE_CLIENT_DIR) + "/page_check.js",
              "http://127.0.0.1:" + std::to_string(bridge.port) + "/", shot, out_json, "--cameras", "6", "--timeout",
              "240"},
             {}, tmp("page_check.log"));
  ASSERT_TRUE(wait_for_output(page, "page_check: page open and connected", 90s)) << page.output();
  const LaunchRun run = launch_pipeline(domain, "page");
  ASSERT_EQ(run.code, 0) << run.output;
  ASSERT_EQ(page.wait(120s), 0) << page.output();
  std::ifstream in(out_json);
  const json got = json::parse(in, nullptr, false);
  ASSERT_FALSE(got.is_discarded()) << page.output();
  EXPECT_GT(got["second"]["trajectoryPoses"].get<int>(), got["first"]["trajectoryPoses"].get<int>());
  EXPECT_GT(got["trajectoryPixels"].get<int>(), 0);
  EXPECT_GE(got["healthRows"].get<int>(), 1);
  ASSERT_TRUE(std::filesystem::exists(shot));
  EXPECT_GT(std::filesystem::file_size(shot), 10000u);
  std::printf("live view page: %s\n  screenshot %s\n", page.output().c_str(), shot.c_str());
  bridge.child->terminate();
  EXPECT_EQ(bridge.child->wait(30s), 0) << bridge.child->output();
}

}  // namespace
}  // namespace omnislam
