// omnislam-budget-manager: the feature budget over all cameras (docs/budget.md).
//   in:  omnislam/rig/calibration (RigCalibration), omnislam/cam/<i>/features (FeatureSet, "state"),
//        omnislam/cam/<i>/depth (DepthSet, "state"), omnislam/optimiser/feedback (TrackingFeedback, "state")
//   out: omnislam/budget/quota (BudgetQuota, "state"), omnislam/budget/selected (SelectedFeatures, "state"),
//        omnislam/health (Health, service "budget_manager")
// Settings: the `budget:` section of --budget-config, else of --config.
#include <atomic>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <variant>

#include <CLI/CLI.hpp>

#include "common/core/memory.hpp"
#include "common/core/log.hpp"
#include "common/transport/cli_options.hpp"
#include "common/transport/health.hpp"
#include "common/transport/service.hpp"
#include "common/transport/topics.hpp"
#include "common/transport/inbox.hpp"
#include "common/transport/typed.hpp"
#include "services/budget_manager/budget_node.hpp"

using namespace omnislam;
using namespace std::chrono_literals;

namespace {

using Event = std::variant<msg::FeatureSet, msg::DepthSet, msg::TrackingFeedback>;

using Inbox = transport::Inbox<Event>;

}  // namespace

int main(int argc, char** argv) {
  memory::keep_freed_memory();  // before the first image-sized allocation (common/core/memory.hpp)
  CLI::App app{"omnislam-budget-manager: selects the features for the optimiser and the trackers' quotas"};
  transport::TransportCli tcli;
  transport::add_transport_options(app, tcli);
  std::string budget_config_file, log_level = "info";
  double frame_wait_ms = 150, max_frame_wait_ms = 1000, wait_margin = 2.0, feedback_wait_ms = 0,
         calibration_timeout_s = 0;
  int max_pending_frames = 8, silent_after_frames = 3;
  bool no_depth = false, fixed_wait = false;
  app.add_option("--budget-config", budget_config_file,
                 "YAML file with a budget: section (default: the budget: section of --config, else defaults)");
  app.add_option("--frame-wait-ms", frame_wait_ms,
                 "an incomplete frame is emitted at the earliest this long after its first input [ms] "
                 "(with --fixed-frame-wait: exactly this long)")
      ->capture_default_str();
  app.add_option("--max-frame-wait-ms", max_frame_wait_ms,
                 "the adaptive wait's upper bound, also the wait before a first frame was seen [ms]")
      ->capture_default_str();
  app.add_option("--wait-margin", wait_margin,
                 "adaptive wait = this x the longest first-to-last-input time of the last 32 frames (>= 1)")
      ->capture_default_str();
  app.add_flag("--fixed-frame-wait", fixed_wait, "do not adapt the wait to the measured stage latency");
  app.add_option("--feedback-wait-ms", feedback_wait_ms,
                 "a complete frame waits at most this long for the optimiser's feedback on the previous one (0 = never) [ms]")
      ->capture_default_str();
  app.add_option("--max-pending-frames", max_pending_frames, "more frames waiting: the oldest is emitted as it is")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  app.add_option("--silent-after-frames", silent_after_frames,
                 "a camera's input missing from this many frames in a row: frames stop waiting for it until it "
                 "sends again (0 = always wait)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1000));
  app.add_flag("--no-depth", no_depth, "do not wait for DepthSets even when the rig has a LiDAR");
  app.add_option("--calibration-timeout-s", calibration_timeout_s, "give up waiting for the calibration (0 = never) [s]");
  app.add_option("--log-level", log_level, "trace|debug|info|warn|error")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  init_logging("budget_manager", log_level);
  transport::install_stop_handlers();

  budget::BudgetNode::Options options;
  const std::string config_source = !budget_config_file.empty() ? budget_config_file : tcli.config_file;
  if (!config_source.empty()) {
    auto c = budget::BudgetConfig::from_yaml_file(config_source);
    if (!c) {
      log().error("{}", c.error().message);
      return 2;
    }
    options.budget = *c;
  }
  options.frame_wait_ns = static_cast<std::int64_t>(frame_wait_ms * 1e6);
  options.max_frame_wait_ns = static_cast<std::int64_t>(max_frame_wait_ms * 1e6);
  options.wait_margin = wait_margin;
  options.adaptive_wait = !fixed_wait;
  options.feedback_wait_ns = static_cast<std::int64_t>(feedback_wait_ms * 1e6);
  options.max_pending_frames = max_pending_frames;
  options.silent_after_frames = silent_after_frames;
  options.expect_depth = !no_depth;
  if (options.frame_wait_ns < 0 || options.feedback_wait_ns < 0 || options.max_frame_wait_ns < 0) {
    log().error("--frame-wait-ms, --max-frame-wait-ms and --feedback-wait-ms must be >= 0");
    return 2;
  }
  if (!(wait_margin >= 1.0)) {
    log().error("--wait-margin must be >= 1, got {}", wait_margin);
    return 2;
  }
  auto cfg = transport::resolve_transport(tcli);
  if (!cfg) {
    log().error("{}", cfg.error().message);
    return 2;
  }
  auto shell = transport::open_service(*cfg, "budget_manager");
  if (!shell) {
    log().error("{}", shell.error().message);
    return 1;
  }
  auto& part = *shell->participant;
  transport::HealthReporter& h = *shell->health;
  NodeSink sink = transport::health_sink(h);
  std::atomic<bool> warned{false};  // since the last frame out: a clean frame sets the state back to OK
  sink.warn = [&h, &warned](const std::string& m) {
    warned = true;
    h.report_error(m);
  };
  budget::BudgetNode node(options, sink);

  auto rigs = transport::RigFollower::create(part, &h);
  auto quota_pub = transport::Publisher<msg::BudgetQuota>::create(part, topics::kBudgetQuota, "state");
  auto selected_pub = transport::Publisher<msg::SelectedFeatures>::create(part, topics::kSelectedFeatures, "state");
  for (const Status& s : {rigs ? ok_status() : Status(rigs.error()), quota_pub ? ok_status() : Status(quota_pub.error()),
                          selected_pub ? ok_status() : Status(selected_pub.error())})
    if (!s) {
      log().error("{}", s.message());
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

  Inbox inbox(512);
  std::vector<std::unique_ptr<transport::Subscriber<msg::FeatureSet>>> feature_subs;
  std::vector<std::unique_ptr<transport::Subscriber<msg::DepthSet>>> depth_subs;
  std::uint64_t version = 0;
  auto apply_rig = [&](const transport::RigSnapshot& snap) {
    version = snap.version;
    if (auto s = node.set_rig(snap.rig); !s) {
      h.report_error(s.message());
      h.set_state(msg::SERVICE_ERROR);
      return;
    }
    // One reader per camera topic: a calibration with fewer cameras drops the
    // extra readers, one with more adds them.
    const std::size_t n = static_cast<std::size_t>(node.num_cameras());
    feature_subs.resize(std::min(feature_subs.size(), n));
    depth_subs.resize(std::min(depth_subs.size(), n));
    for (std::size_t i = feature_subs.size(); i < n; ++i) {
      feature_subs.push_back(transport::subscribe_into<msg::FeatureSet>(part, topics::camera_features(static_cast<int>(i)), "state", inbox, h));
      depth_subs.push_back(transport::subscribe_into<msg::DepthSet>(part, topics::camera_depth(static_cast<int>(i)), "state", inbox, h));
    }
    h.set_state(msg::SERVICE_OK);
    log().info("calibration v{} '{}': {} cameras{}", snap.version, snap.msg.rig_name().to_string(), n,
               snap.rig.lidar ? " + LiDAR" : "");
  };
  apply_rig(**first);
  auto feedback_sub = transport::subscribe_into<msg::TrackingFeedback>(part, topics::kTrackingFeedback, "state", inbox, h);
  if (!feedback_sub) return 1;

  // Quota first: the trackers must have frame k's quota before frame k+1's image.
  auto publish = [&](std::vector<budget::BudgetOutput>&& outs) {
    for (auto& o : outs) {
      if (auto s = (*quota_pub)->publish(o.quota); !s) h.report_error(s.message());
      if (auto s = (*selected_pub)->publish(o.selected); !s) h.report_error(s.message());
    }
    if (!outs.empty() && !warned.exchange(false)) h.set_state(msg::SERVICE_OK);
  };
  while (!transport::stop_requested()) {
    if (auto snap = (*rigs)->latest(); snap && snap->version != version) apply_rig(*snap);
    auto e = inbox.pop(5ms);
    const TimeNs now = steady_now_ns();
    if (e) {
      if (auto* fs = std::get_if<msg::FeatureSet>(&*e)) {
        publish(node.on_features(std::move(*fs), now));
        continue;
      }
      if (auto* ds = std::get_if<msg::DepthSet>(&*e)) {
        publish(node.on_depth(std::move(*ds), now));
        continue;
      }
      if (auto* fb = std::get_if<msg::TrackingFeedback>(&*e)) node.on_feedback(*fb);
    }
    publish(node.poll(now));
  }
  h.set_state(msg::SERVICE_STOPPING);
  log().info("stopping");
  return 0;
}
