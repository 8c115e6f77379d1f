// bench_live_bridge: does the live view cost the pipeline anything? Runs the
// lockstep pipeline (deploy/launch/pipeline.yaml) on a simulated ladybug5
// sequence, alternately alone (the reference, measured in the same run) and
// with omnislam-live-bridge serving a client that subscribes to every channel,
// raw images included, and never reads. Prints per run the end-to-end latency
// (RigPose trace: optimiser stamp - replayer stamp) and the sustained pose rate,
// then the ratios with/without.
// The bridge runs with its defaults (thumbnails: the stalled client subscribes
// to them), or with --raw-images also offering every raw image as CDR.
// --stalled 0 runs the bridge with no client at all (its own cost, to tell
// it apart from the stalled client's).
//   bench_live_bridge [--seconds 4] [--scale 0.25] [--pairs 2] [--domain 225] [--raw-images 0|1] [--stalled 1|0]
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <regex>
#include <string>
#include <vector>

#include "common/core/subprocess.hpp"
#include "common/mcap/reader.hpp"
#include "common/msg/cdr.hpp"
#include "common/msg/messages.hpp"
#include "tests/live_view/stalled_client.hpp"

using namespace omnislam;
using namespace std::chrono_literals;

namespace {

struct RunStats {
  std::size_t poses = 0;
  double mean_ms = 0, median_ms = 0, p95_ms = 0, hz = 0;
  std::uint64_t dropped = 0;
};

RunStats stats_of(const std::string& mcap_path) {
  RunStats s;
  auto r = mcap::Reader::open(mcap_path);
  if (!r.ok()) {
    std::fprintf(stderr, "%s\n", r.message().c_str());
    return s;
  }
  std::vector<double> lat;
  std::int64_t first = 0, last = 0;
  while (true) {
    auto m = (*r)->next();
    if (!m.ok() || !*m) break;
    const auto& ch = (*r)->channels().at((*m)->channel_id);
    if (ch.topic != "omnislam/rig/pose") continue;
    auto p = msg::decode<msg::RigPose>((*m)->data, ch.topic);
    if (!p.ok()) continue;
    std::int64_t src = 0, pose = 0;
    for (const auto& st : p->trace().stages()) {
      if (st.stage().to_string() == "replayer") src = st.stamp_ns();
      if (st.stage().to_string() == "optimiser") pose = st.stamp_ns();
    }
    if (!src || !pose) continue;
    lat.push_back(static_cast<double>(pose - src) / 1e6);
    if (!first) first = pose;
    last = std::max(last, pose);
  }
  s.poses = lat.size();
  if (lat.empty()) return s;
  std::sort(lat.begin(), lat.end());
  for (double v : lat) s.mean_ms += v / static_cast<double>(lat.size());
  s.median_ms = lat[(lat.size() - 1) / 2];
  s.p95_ms = lat[static_cast<std::size_t>(std::ceil(0.95 * static_cast<double>(lat.size()))) - 1];
  s.hz = lat.size() > 1 ? static_cast<double>(lat.size() - 1) * 1e9 / static_cast<double>(last - first) : 0;
  return s;
}

bool g_stalled = true;

RunStats run(const std::string& dataset, int domain, bool with_bridge, bool raw_images, int index) {
  const std::string tag = std::filesystem::temp_directory_path() / ("omnislam_bench_live_" + std::to_string(index));
  const std::string rec = tag + ".mcap";
  std::filesystem::remove(rec);
  const std::vector<std::string> env = {"OMNISLAM_DOMAIN_ID=" + std::to_string(domain)};
  std::unique_ptr<Child> bridge;
  std::unique_ptr<live::StalledClient> stalled;
  if (with_bridge) {
    std::vector<std::string> cmd = {OMNISLAM_LIVE_BRIDGE, "--port", "0"};
    if (raw_images) {
      for (const char* t : {"--topics", "omnislam/rig/calibration", "omnislam/rig/pose", "omnislam/map/points",
                            "omnislam/budget/selected", "omnislam/cam/<i>/features", "omnislam/cam/<i>/image",
                            "omnislam/health"})
        cmd.push_back(t);
    }
    bridge = std::make_unique<Child>(cmd, env, tag + "_bridge.log");
    const auto port = wait_for_output(*bridge, "live view: http://127\\.0\\.0\\.1:([0-9]+)/", 30s);
    if (!port) {
      std::fprintf(stderr, "the bridge did not start:\n%s\n", bridge->output().c_str());
      std::exit(1);
    }
    if (g_stalled) stalled = std::make_unique<live::StalledClient>(std::stoi(*port));
  }
  Child launch({OMNISLAM_LAUNCH, std::string(OMNISLAM_DEPLOY_DIR) + "/launch/pipeline.yaml", "--dataset", dataset,
                "--set", "recording=" + rec, "--status-every", "0", "--no-usage"},
               env, tag + "_launch.log");
  if (stalled) {
    stalled->read_channels_until(raw_images ? "omnislam/cam/0/image" : "live/cam/0/image", 120s);
    stalled->subscribe_all();
  }
  if (launch.wait(900s) != 0) {
    std::fprintf(stderr, "the pipeline failed:\n%s\n", launch.output().c_str());
    std::exit(1);
  }
  RunStats s = stats_of(rec);
  if (bridge) {
    bridge->terminate();
    bridge->wait(30s);
    std::smatch m;
    const std::string out = bridge->output();
    if (std::regex_search(out, m, std::regex("messages sent, ([0-9]+) dropped"))) s.dropped = std::stoull(m[1]);
  }
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  double seconds = 4, scale = 0.25;
  int pairs = 2, domain = 225, raw_images = 0;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--seconds") seconds = std::atof(argv[i + 1]);
    else if (a == "--scale") scale = std::atof(argv[i + 1]);
    else if (a == "--pairs") pairs = std::atoi(argv[i + 1]);
    else if (a == "--domain") domain = std::atoi(argv[i + 1]);
    else if (a == "--raw-images") raw_images = std::atoi(argv[i + 1]);
    else if (a == "--stalled") g_stalled = std::atoi(argv[i + 1]) != 0;
    else {
      std::fprintf(stderr, "usage: bench_live_bridge [--seconds 4] [--scale 0.25] [--pairs 2] [--domain 225] [--raw-images 0|1] [--stalled 1|0]\n");
      return 2;
    }
  }
  if (argc % 2 == 0 || !(seconds > 0) || !(scale > 0) || pairs < 1 || domain < 0 || domain > 232) {
    std::fprintf(stderr, "usage: bench_live_bridge [--seconds S > 0] [--scale F > 0] [--pairs N >= 1] [--domain 0..232]\n");
    return 2;
  }
  char name[128];
  std::snprintf(name, sizeof name, "omnislam_bench_live_seq_%g_%g", seconds, scale);
  const std::string dataset = (std::filesystem::temp_directory_path() / name).string();
  if (!std::filesystem::exists(dataset + "/rig.yaml")) {
    Child sim({OMNISLAM_SIMULATE, "--preset", "ladybug5", "--scale", std::to_string(scale), "--duration",
               std::to_string(seconds), "--trajectory", "loop", "--seed", "7", "--lidar-beams", "32", "--out", dataset},
              {}, dataset + ".log");
    if (sim.wait(1800s) != 0) {
      std::fprintf(stderr, "simulation failed:\n%s\n", sim.output().c_str());
      return 1;
    }
  }
  std::printf("bench_live_bridge: ladybug5 x%g, %g s, lockstep pipeline; %d pairs (alone, with bridge%s%s)\n",
              scale, seconds, pairs, raw_images ? " offering raw images" : " (defaults)",
              g_stalled ? " + a client that never reads" : ", no client");
  std::printf("%-28s %6s %10s %10s %10s %9s %9s\n", "run", "poses", "mean ms", "median ms", "p95 ms", "poses/s", "dropped");
  std::vector<RunStats> alone, with;
  for (int k = 0; k < pairs; ++k) {
    for (bool b : {false, true}) {
      const RunStats s = run(dataset, domain, b, raw_images != 0, 2 * k + b);
      (b ? with : alone).push_back(s);
      std::printf("%-28s %6zu %10.1f %10.1f %10.1f %9.2f %9llu\n", b ? (g_stalled ? "with bridge + stalled client" : "with bridge, no client") : "alone",
                  s.poses, s.mean_ms, s.median_ms, s.p95_ms, s.hz, static_cast<unsigned long long>(s.dropped));
      std::fflush(stdout);
    }
  }
  auto mean = [](const std::vector<RunStats>& v, double RunStats::*f) {
    double m = 0;
    for (const auto& s : v) m += s.*f / static_cast<double>(v.size());
    return m;
  };
  std::printf("ratio with/alone: mean latency %.3f, median latency %.3f, p95 latency %.3f, poses/s %.3f\n",
              mean(with, &RunStats::mean_ms) / mean(alone, &RunStats::mean_ms),
              mean(with, &RunStats::median_ms) / mean(alone, &RunStats::median_ms),
              mean(with, &RunStats::p95_ms) / mean(alone, &RunStats::p95_ms),
              mean(with, &RunStats::hz) / mean(alone, &RunStats::hz));
  return 0;
}
