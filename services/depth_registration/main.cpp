// omnislam-depth-registration: LiDAR depth for every camera's features.
//   in:  omnislam/rig/calibration (RigCalibration), omnislam/lidar/scan (PointCloud, "sensor"),
//        omnislam/cam/<i>/features (FeatureSet, "state"), omnislam/rig/pose (RigPose, "state", optional)
//   out: omnislam/cam/<i>/depth (DepthSet, "state"), omnislam/health (Health)
// Settings: the `depth:` section of --config (docs/depth-registration.md).
#include <condition_variable>
#include <deque>
#include <mutex>
#include <variant>

#include <CLI/CLI.hpp>

#include "common/core/memory.hpp"
#include "common/core/cli.hpp"

#include "common/core/log.hpp"
#include "common/transport/cli_options.hpp"
#include "common/transport/health.hpp"
#include "common/transport/service.hpp"
#include "common/transport/topics.hpp"
#include "common/transport/inbox.hpp"
#include "common/transport/typed.hpp"
#include "services/depth_registration/depth_node.hpp"

using namespace omnislam;
using namespace std::chrono_literals;

namespace {

using Event = std::variant<msg::PointCloud, msg::FeatureSet, msg::RigPose>;

using Inbox = transport::Inbox<Event>;

}  // namespace

int main(int argc, char** argv) {
  memory::keep_freed_memory();  // before the first image-sized allocation (common/core/memory.hpp)
  CLI::App app{"omnislam-depth-registration: LiDAR depth (with sigma and reason codes) for visual features"};
  transport::TransportCli tcli;
  transport::add_transport_options(app, tcli);
  double wait_for_scan_ms = 120, pose_wait_ms = 0;
  double calibration_timeout_s = 0;
  bool no_poses = false;
  std::string log_level = "info";
  app.add_option("--wait-for-scan-ms", wait_for_scan_ms,
                 "how long a feature set newer than every scan waits for the scan covering it [ms]")
      ->capture_default_str();
  app.add_option("--calibration-timeout-s", calibration_timeout_s, "give up waiting for the calibration (0 = never) [s]");
  app.add_flag("--no-poses", no_poses, "ignore omnislam/rig/pose (no motion compensation)");
  app.add_option("--pose-wait-ms", pose_wait_ms,
                 "lockstep: a FeatureSet waits at most this long for the pose of the frame before it, so that the "
                 "motion compensation does not depend on delivery order (0 = never waits) [ms]")
      ->capture_default_str();
  omnislam::cli::add_log_level(app, log_level);
  if (auto rc = omnislam::cli::parse(app, argc, argv)) return *rc;
  init_logging("depth_registration", log_level);
  transport::install_stop_handlers();

  depth::DepthNode::Options options;
  if (!tcli.config_file.empty()) {
    auto c = depth::read_depth_config(tcli.config_file);
    if (!c) {
      log().error("{}", c.error().message);
      return 2;
    }
    options.depth = *c;
  }
  options.wait_for_scan_ns = static_cast<std::int64_t>(wait_for_scan_ms * 1e6);
  options.pose_wait_ns = static_cast<std::int64_t>(pose_wait_ms * 1e6);
  if (options.pose_wait_ns < 0) {
    log().error("--pose-wait-ms must be >= 0, got {}", pose_wait_ms);
    return 2;
  }
  options.use_poses = !no_poses;
  auto cfg = transport::resolve_transport(tcli);
  if (!cfg) {
    log().error("{}", cfg.error().message);
    return 2;
  }
  auto shell = transport::open_service(*cfg, "depth_registration");
  if (!shell) {
    log().error("{}", shell.error().message);
    return 1;
  }
  transport::Participant& part = *shell->participant;
  transport::HealthReporter& h = *shell->health;
  NodeSink sink = transport::health_sink(h);
  depth::DepthNode node(options, sink);

  auto rigs = transport::RigFollower::create(part, &h);
  if (!rigs) {
    log().error("{}", rigs.error().message);
    return 1;
  }
  const auto timeout = transport::calibration_wait_limit(calibration_timeout_s);
  log().info("waiting for {}", topics::kRigCalibration);
  auto first = (*rigs)->wait(timeout);
  if (!first) {
    if (transport::stop_requested()) return 0;
    log().error("{}", first.error().message);
    return 1;
  }

  Inbox inbox(256);
  std::vector<std::unique_ptr<transport::Publisher<msg::DepthSet>>> outputs;
  std::vector<std::unique_ptr<transport::Subscriber<msg::FeatureSet>>> feature_subs;
  std::uint64_t version = 0;
  auto apply_rig = [&](const transport::RigSnapshot& snap) {
    version = snap.version;
    if (auto s = node.set_rig(snap.rig); !s) {
      h.report_error(s.message());
      h.set_state(msg::SERVICE_ERROR);
      return;
    }
    const int n = node.num_cameras();
    for (int i = static_cast<int>(outputs.size()); i < n; ++i) {
      auto pub = transport::Publisher<msg::DepthSet>::create(part, topics::camera_depth(i), "state");
      if (!pub) {
        h.report_error(pub.error().message);
        outputs.push_back(nullptr);
      } else {
        outputs.push_back(std::move(*pub));
      }
      feature_subs.push_back(transport::subscribe_into<msg::FeatureSet>(part, topics::camera_features(i), "state", inbox, h));
    }
    // The first scans' buffers from pages touched now (it faulted in ~12 MiB
    // during the first frames of the full-size ladybug5; common/core/memory.hpp).
    memory::prefault_heap(std::size_t{16} << 20);
    h.set_state(msg::SERVICE_OK);
    log().info("calibration v{} '{}': {} cameras", snap.version, snap.msg.rig_name().to_string(), n);
  };
  apply_rig(**first);
  auto scan_sub = transport::subscribe_into<msg::PointCloud>(part, topics::kLidarScan, "sensor", inbox, h);
  auto pose_sub = transport::subscribe_into<msg::RigPose>(part, topics::kRigPose, "state", inbox, h);
  if (!scan_sub || !pose_sub) return 1;

  auto publish = [&](std::vector<msg::DepthSet>&& sets) {
    for (auto& d : sets) {
      const std::size_t i = d.camera_index();
      if (i >= outputs.size() || !outputs[i]) continue;
      if (auto s = outputs[i]->publish(d); !s) h.report_error(s.message());
    }
  };
  while (!transport::stop_requested()) {
    if (auto snap = (*rigs)->latest(); snap && snap->version != version) apply_rig(*snap);
    auto e = inbox.pop(5ms);
    const TimeNs now = steady_now_ns();
    if (e) {
      if (auto* scan = std::get_if<msg::PointCloud>(&*e)) {
        node.on_scan(*scan);
      } else if (auto* pose = std::get_if<msg::RigPose>(&*e)) {
        node.on_pose(*pose);
      } else if (auto* fs = std::get_if<msg::FeatureSet>(&*e)) {
        publish(node.on_features(*fs, now));
        continue;
      }
    }
    publish(node.poll(now));
  }
  h.set_state(msg::SERVICE_STOPPING);
  log().info("stopping");
  return 0;
}
