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
//   build folder;
// - a recording converted by omnislam-convert --foxglove, read by Foxglove's
//   own MCAP library (client/mcap_check.js): the recorded topics unchanged,
//   the converted channels valid against Foxglove's schemas and equal to
//   what the recording holds (poses bit for bit, every camera's features,
//   the final map).
// DDS domains 220 to 222.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <regex>
#include <set>
#include <sstream>

#include <Eigen/Geometry>
#include <thread>

#include <nlohmann/json.hpp>

#include "common/core/subprocess.hpp"
#include "common/mcap/reader.hpp"
#include "common/msg/cdr.hpp"
#include "common/msg/messages.hpp"
#include "common/transport/topics.hpp"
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
LaunchRun launch_pipeline(int domain, const std::string& tag, std::vector<std::string> extra = {}) {
  LaunchRun run;
  run.recording = tmp(tag + ".mcap");
  std::filesystem::remove(run.recording);
  std::vector<std::string> cmd = {OMNISLAM_LAUNCH, std::string(OMNISLAM_DEPLOY_DIR) + "/launch/pipeline.yaml",
                                  "--dataset", sequence(), "--set", "recording=" + run.recording, "--status-every",
                                  "0", "--log-dir", tmp(tag + "_logs")};
  for (auto& e : extra) cmd.push_back(std::move(e));
  Child launch(cmd, {"OMNISLAM_DOMAIN_ID=" + std::to_string(domain)}, tmp(tag + "_launch.log"));
  run.code = launch.wait(300s);
  run.output = launch.output();
  return run;
}

/// RigPoses as a Node client wrote them ({frame_seq, exposure_ns as strings, state, t, q x y z w,
/// num_inliers}), by frame, as PoseRecord (q w x y z).
std::map<std::uint64_t, integration::PoseRecord> poses_of(const json& poses) {
  std::map<std::uint64_t, integration::PoseRecord> out;
  for (const auto& p : poses) {
    integration::PoseRecord x;
    x.frame_seq = std::stoull(p["frame_seq"].get<std::string>());
    x.exposure_ns = std::stoll(p["exposure_ns"].get<std::string>());
    x.state = p["state"].get<int>();
    for (int i = 0; i < 3; ++i) x.t[i] = p["t"][i].get<double>();
    for (int i = 0; i < 4; ++i) x.q[(i + 1) % 4] = p["q"][i].get<double>();
    x.num_inliers = p["num_inliers"].get<std::uint32_t>();
    out[x.frame_seq] = x;
  }
  return out;
}

/// Every live/pose value ({sec, nsec, frame_id, t, q x y z w}) against the recorded pose of its
/// exposure, exactly; returns how many were checked.
int check_live_poses(const json& live_poses, const std::map<std::uint64_t, integration::PoseRecord>& recorded) {
  std::map<std::int64_t, const integration::PoseRecord*> by_exposure;
  for (const auto& [k, p] : recorded) by_exposure[p.exposure_ns] = &p;
  int checked = 0;
  for (const auto& p : live_poses) {
    const std::int64_t stamp = p["sec"].get<std::int64_t>() * 1000000000 + p["nsec"].get<std::int64_t>();
    auto it = by_exposure.find(stamp);
    EXPECT_NE(it, by_exposure.end()) << "live/pose at " << stamp << " matches no recorded pose";
    if (it == by_exposure.end()) continue;
    for (int i = 0; i < 3; ++i) EXPECT_EQ(p["t"][i].get<double>(), it->second->t[i]);
    for (int i = 0; i < 4; ++i) EXPECT_EQ(p["q"][i].get<double>(), it->second->q[(i + 1) % 4]);  // x y z w
    EXPECT_EQ(p["frame_id"], "world");
    ++checked;
  }
  return checked;
}

/// The largest start-aligned position error of a run against a TUM file (written out here, apart
/// from eval::StartAlignment): aligned at the first METRIC / RELOCALISED pose with a reference pose
/// within 5 ms, then |A G(t) - E(t)| for every such pose.
double max_start_aligned_error(const std::map<std::uint64_t, integration::PoseRecord>& run, const std::string& tum) {
  std::map<std::int64_t, Eigen::Isometry3d> ref;
  std::ifstream f(tum);
  for (std::string line; std::getline(f, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream in(line);
    std::string stamp;
    double x, y, z, qx, qy, qz, qw;
    in >> stamp >> x >> y >> z >> qx >> qy >> qz >> qw;
    const auto dot = stamp.find('.');
    const std::int64_t ns = std::stoll(stamp.substr(0, dot)) * 1000000000 + std::stoll((stamp.substr(dot + 1) + "000000000").substr(0, 9));
    Eigen::Isometry3d G = Eigen::Isometry3d::Identity();
    G.linear() = Eigen::Quaterniond(qw, qx, qy, qz).normalized().toRotationMatrix();
    G.translation() = Eigen::Vector3d(x, y, z);
    ref[ns] = G;
  }
  std::optional<Eigen::Isometry3d> A;
  double worst = 0;
  for (const auto& [seq, p] : run) {
    if (p.state != msg::TRACKING_METRIC && p.state != msg::TRACKING_RELOCALISED) continue;
    auto it = ref.lower_bound(p.exposure_ns);
    const Eigen::Isometry3d* G = nullptr;
    std::int64_t best = 5'000'001;
    for (auto c : {it, it == ref.begin() ? ref.end() : std::prev(it)})
      if (c != ref.end() && std::llabs(c->first - p.exposure_ns) < best) best = std::llabs(c->first - p.exposure_ns), G = &c->second;
    if (!G) continue;
    Eigen::Isometry3d E = Eigen::Isometry3d::Identity();
    E.linear() = Eigen::Quaterniond(p.q[0], p.q[1], p.q[2], p.q[3]).normalized().toRotationMatrix();
    E.translation() = Eigen::Vector3d(p.t[0], p.t[1], p.t[2]);
    if (!A) A = E * G->inverse();
    worst = std::max(worst, ((*A * *G).translation() - E.translation()).norm());
  }
  return worst;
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
      {"live/scene", "foxglove.SceneUpdate"},
      {"live/cam/5/features", "foxglove.ImageAnnotations"}};
  for (const auto& [topic, schema] : expected_schema) {
    ASSERT_TRUE(channels.count(topic)) << topic << " not advertised";
    EXPECT_EQ(channels[topic].first, schema) << topic;
    EXPECT_EQ(channels[topic].second, topic.rfind("live/", 0) == 0 ? "jsonschema" : "omgidl") << topic;
  }
  EXPECT_EQ(got["unsubscribed_topic"], "omnislam/replay/ack");
  EXPECT_EQ(got["after_unsubscribe"].get<int>(), 0) << "messages kept coming after the unsubscribe";

  // Every pose the recorder wrote, decoded by the independent client: the same values, bit for bit.
  const auto client = poses_of(got["poses"]);
  EXPECT_EQ(client.size(), recorded.size());
  EXPECT_EQ(integration::compare_exactly(recorded, client, "the Foxglove client's poses"), 0);
  // live/pose (foxglove.PoseInFrame, JSON) carries the same values for every usable pose.
  const int live_checked = check_live_poses(got["live_poses"], recorded);
  EXPECT_GE(live_checked, frames / 2);

  bridge.child->terminate();
  ASSERT_EQ(bridge.child->wait(30s), 0) << bridge.child->output();
  const std::uint64_t dropped = dropped_from(bridge.child->output());
  EXPECT_GT(dropped, 0u) << "the stalled client (subscribed to " << ids.size()
                         << " channels) lost nothing?\n" << bridge.child->output();
  std::printf("live view: %d poses compared, %d live/pose values, %llu messages dropped for the stalled client\n",
              static_cast<int>(recorded.size()), live_checked, static_cast<unsigned long long>(dropped));
}

/// What a recording holds, read with our reader, counted independently of the live converter.
struct RecordingFacts {
  std::map<std::string, int> counts;                 // per topic
  std::vector<std::string> camera_names;             // of the last calibration
  std::map<std::uint32_t, std::size_t> observations;  // per camera: selected observations over the run
  std::size_t final_map_points = 0;                  // snapshots and deltas applied
  int usable_poses = 0;
};
RecordingFacts facts_of(const std::string& path) {
  RecordingFacts f;
  auto r = mcap::Reader::open(path);
  EXPECT_TRUE(r.ok()) << r.message();
  if (!r.ok()) return f;
  std::set<std::uint64_t> map;
  while (true) {
    auto m = (*r)->next();
    EXPECT_TRUE(m.ok()) << m.message();
    if (!m.ok() || !*m) break;
    const std::string& topic = (*r)->channels().at((*m)->channel_id).topic;
    ++f.counts[topic];
    if (topic == topics::kRigCalibration) {
      auto c = msg::decode<msg::RigCalibration>((*m)->data, topic);
      EXPECT_TRUE(c.ok()) << c.message();
      if (!c.ok()) continue;
      f.camera_names.clear();
      for (const auto& cam : c->cameras()) f.camera_names.push_back(cam.name().to_string());
    } else if (topic == topics::kSelectedFeatures) {
      auto s = msg::decode<msg::SelectedFeatures>((*m)->data, topic);
      EXPECT_TRUE(s.ok()) << s.message();
      if (s.ok())
        for (const auto& o : s->observations()) ++f.observations[o.camera_index()];
    } else if (topic == topics::kMapPoints) {
      auto p = msg::decode<msg::MapPoints>((*m)->data, topic);
      EXPECT_TRUE(p.ok()) << p.message();
      if (!p.ok()) continue;
      if (p->full_snapshot()) map.clear();
      for (const auto& q : p->points()) map.insert(q.id());
      for (auto id : p->removed_ids()) map.erase(id);
    } else if (topic == topics::kRigPose) {
      auto p = msg::decode<msg::RigPose>((*m)->data, topic);
      if (p.ok() && p->state() != msg::TRACKING_INITIALISING && p->state() != msg::TRACKING_LOST) ++f.usable_poses;
    }
  }
  f.final_map_points = map.size();
  return f;
}

TEST(LiveView, ARecordingConvertedForFoxgloveHasTheBridgesChannelsAsFoxglovesMcapLibraryReadsThem) {
  const int domain = 222;
  const int frames = integration::frame_count(sequence());
  // The launch file's live view on: the bridge runs beside the pipeline and ends with it.
  const LaunchRun run = launch_pipeline(domain, "fox", {"--set", "live_view=true", "--set", "live_port=0", "--set",
                                                        "live_ground_truth=" + sequence() + "/groundtruth_tum.txt"});
  ASSERT_EQ(run.code, 0) << run.output;
  EXPECT_TRUE(std::regex_search(run.output, std::regex("live view: http://127\\.0\\.0\\.1:[0-9]+/"))) << run.output;
  EXPECT_NE(run.output.find("live bridge: 0 clients"), std::string::npos) << run.output;
  const auto recorded = integration::recorded_poses(run.recording);
  ASSERT_EQ(static_cast<int>(recorded.size()), frames);
  const RecordingFacts in = facts_of(run.recording);
  ASSERT_EQ(in.camera_names.size(), 6u);

  const std::string converted = tmp("fox_converted.mcap");
  std::filesystem::remove(converted);
  Child convert({OMNISLAM_CONVERT, "--foxglove", run.recording, converted}, {}, tmp("fox_convert.log"));
  ASSERT_EQ(convert.wait(120s), 0) << convert.output();
  const std::string out_json = tmp("mcap_check.json");
  std::filesystem::remove(out_json);
  Child node({OMNISLAM_NODE, std::string(OMNISLAM_LIVE_CLIENT_DIR) + "/mcap_check.js", converted, out_json}, {},
             tmp("mcap_check.log"));
  ASSERT_EQ(node.wait(120s), 0) << node.output();
  std::ifstream json_in(out_json);
  const json got = json::parse(json_in, nullptr, false);
  ASSERT_FALSE(got.is_discarded()) << node.output();
  EXPECT_TRUE(got["schema_errors"].empty()) << got["schema_errors"].dump(1);
  EXPECT_TRUE(got["decode_errors"].empty()) << got["decode_errors"].dump(1);

  // The recorded topics are all there, as many messages as before; the converted ones beside them.
  const RecordingFacts out = facts_of(converted);
  for (const auto& [topic, n] : in.counts) EXPECT_EQ(out.counts.count(topic) ? out.counts.at(topic) : 0, n) << topic;
  std::map<std::string, std::pair<std::string, std::string>> channels;  // topic -> (schema, encodings)
  for (const auto& c : got["channels"])
    channels[c["topic"]] = {c["schemaName"].get<std::string>(),
                            c["messageEncoding"].get<std::string>() + "/" + c["schemaEncoding"].get<std::string>()};
  std::map<std::string, std::string> expected_schema = {
      {"live/pose", "foxglove.PoseInFrame"},     {"live/trajectory", "foxglove.PosesInFrame"},
      {"live/tf", "foxglove.FrameTransform"},    {"live/tf/cameras", "foxglove.FrameTransforms"},
      {"live/map", "foxglove.PointCloud"},       {"live/health", "omnislam.live.Health"},
      {"live/scene", "foxglove.SceneUpdate"}};
  for (int i = 0; i < 6; ++i) {
    expected_schema["live/cam/" + std::to_string(i) + "/features"] = "foxglove.ImageAnnotations";
    expected_schema["live/cam/" + std::to_string(i) + "/image"] = "foxglove.CompressedImage";
  }
  for (const auto& [topic, schema] : expected_schema) {
    ASSERT_TRUE(channels.count(topic)) << topic << " not in the converted recording";
    EXPECT_EQ(channels[topic].first, schema) << topic;
    EXPECT_EQ(channels[topic].second, "json/jsonschema") << topic;
  }
  EXPECT_EQ(channels["omnislam/rig/pose"], (std::pair<std::string, std::string>{"omnislam::msg::RigPose", "cdr/omgidl"}));

  // Poses: decoded from CDR by Foxglove's library, and as live/pose, the recorded values bit for bit.
  EXPECT_EQ(integration::compare_exactly(recorded, poses_of(got["poses"]), "the converted recording's RigPoses"), 0);
  EXPECT_EQ(static_cast<int>(got["live_poses"].size()), in.usable_poses) << "one live/pose per usable pose";
  EXPECT_GE(in.usable_poses, frames / 2);
  EXPECT_EQ(check_live_poses(got["live_poses"], recorded), in.usable_poses);
  EXPECT_EQ(got["counts"]["live/tf"].get<int>(), in.usable_poses);

  // The cameras, every selected observation on its camera's overlay, the final map, the thumbnails.
  std::vector<std::string> tf_cameras;
  for (const auto& c : got["tf_cameras"]) tf_cameras.push_back(c.get<std::string>());
  EXPECT_EQ(tf_cameras, in.camera_names);
  EXPECT_EQ(got["counts"]["live/scene"].get<int>(), 1);
  for (std::uint32_t i = 0; i < 6; ++i) {
    const std::string cam = "live/cam/" + std::to_string(i);
    EXPECT_EQ(got["counts"][cam + "/features"].get<int>(), frames) << cam;
    EXPECT_EQ(got["feature_points"][cam + "/features"].get<std::size_t>(), in.observations.at(i)) << cam;
    const json& im = got["images"][cam + "/image"];
    EXPECT_GE(im["jpeg"].get<int>() + im["png"].get<int>(), 1) << cam;
    EXPECT_EQ(im["other"].get<int>(), 0) << cam;
    EXPECT_EQ(im["format_mismatch"].get<int>(), 0) << cam;
  }
  ASSERT_TRUE(got["map"].is_object()) << "no live/map";
  EXPECT_EQ(got["map"]["points"].get<std::size_t>(), in.final_map_points);
  EXPECT_GT(in.final_map_points, 100u);
  EXPECT_EQ(got["map"]["fields"], json::parse(R"(["x","y","z","from_lidar"])"));
  std::printf("foxglove convert: %zu channels, %d poses, %zu map points, %s\n", channels.size(), in.usable_poses,
              in.final_map_points, convert.output().substr(0, convert.output().find('\n')).c_str());
}

TEST(LiveView, BuiltInPageShowsTheTrajectoryAndCameraPanelsUpdatingInHeadlessChromium) {
  const int domain = 221;
  const std::string gt = sequence() + "/groundtruth_tum.txt";
  Bridge bridge = start_bridge(domain, "page", {"--ground-truth", gt});
  ASSERT_GT(bridge.port, 0) << bridge.child->output();
  const std::string shot = std::string(OMNISLAM_LIVE_OUT_DIR) + "/live_view_page.png";
  const std::string out_json = tmp("page.json");
  std::filesystem::remove(shot);
  Child page({OMNISLAM_NODE, std::string(OMNISLAM_LIVE_CLIENT_DIR) + "/page_check.js",
              "http://127.0.0.1:" + std::to_string(bridge.port) + "/", shot, out_json, "--cameras", "6",
              "--ground-truth", "--timeout", "240"},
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
  // The ground truth: every pose of the file (fewer than the 10000 sent at most), drawn; the start-aligned
  // error shown is that of a 2 s simulated run.
  int gt_poses = 0;
  {
    std::ifstream f(gt);
    for (std::string line; std::getline(f, line);)
      if (!line.empty() && line[0] != '#') ++gt_poses;
  }
  ASSERT_GT(gt_poses, 10);
  EXPECT_EQ(got["second"]["groundTruthPoses"].get<int>(), gt_poses);
  EXPECT_GT(got["groundTruthPixels"].get<int>(), 0);
  // The page shows the error of whichever pose the last statistics saw (3 decimals): within the run's.
  const double error_m = std::stod(got["poseError"].get<std::string>());
  const double worst_m = max_start_aligned_error(integration::recorded_poses(run.recording), gt);
  EXPECT_GT(worst_m, 0.0);
  EXPECT_LT(worst_m, 0.1);  // a 2 s simulated run (measured 0.03 m)
  EXPECT_GE(error_m, 0.0);
  EXPECT_LE(error_m, worst_m + 0.0005);
  ASSERT_TRUE(std::filesystem::exists(shot));
  EXPECT_GT(std::filesystem::file_size(shot), 10000u);
  std::printf("live view page: %s\n  screenshot %s\n", page.output().c_str(), shot.c_str());
  bridge.child->terminate();
  EXPECT_EQ(bridge.child->wait(30s), 0) << bridge.child->output();
}

}  // namespace
}  // namespace omnislam
