// omnislam-tracker --camera <i>: the feature tracker of one camera as a DDS
// service (docs/tracker.md). Waits for the rig calibration, then for every
// image on omnislam/cam/<i>/image publishes a FeatureSet on
// omnislam/cam/<i>/features (the image's trace carried over, stage
// "tracker<i>" added), obeying the latest quota for camera i from
// omnislam/budget/quota (else tracker.default_quota). A bad image gets a
// Health warning and an empty FeatureSet; the service goes on.
#include <mutex>
#include <optional>

#include <CLI/CLI.hpp>

#include "common/core/memory.hpp"
#include "common/core/cli.hpp"

#include "common/core/log.hpp"
#include "common/msg/trace.hpp"
#include "common/msg/validate.hpp"
#include "common/transport/cli_options.hpp"
#include "common/transport/health.hpp"
#include "common/transport/service.hpp"
#include "common/transport/topics.hpp"
#include "services/tracker/feature_msg.hpp"
#include "services/tracker/tracker_node.hpp"

using namespace omnislam;
using namespace std::chrono_literals;

int main(int argc, char** argv) {
  memory::keep_freed_memory();  // before the first image-sized allocation (common/core/memory.hpp)
  int camera = 0;
  std::string tracker_config_file, mask_file, log_level = "info";
  double calibration_timeout_s = 0;
  transport::TransportCli transport_cli;
  CLI::App app{"omnislam-tracker: FAST + KLT + ORB feature tracker of one camera"};
  app.add_option("--camera", camera, "camera index into the rig calibration")->required()->check(CLI::Range(0, 255));
  app.add_option("--tracker-config", tracker_config_file,
                 "YAML file with a tracker: section (default: the tracker: section of --config, else defaults)");
  app.add_option("--mask", mask_file, "mask image (non-zero = usable), overrides tracker.mask_file");
  app.add_option("--calibration-timeout", calibration_timeout_s,
                 "give up (exit 1) when no calibration arrives within this many seconds; 0 = wait forever");
  omnislam::cli::add_log_level(app, log_level);
  transport::add_transport_options(app, transport_cli);
  if (auto rc = omnislam::cli::parse(app, argc, argv)) return *rc;

  const std::string name = tracker_service::service_name(camera);
  init_logging(name, log_level);
  const std::string config_source = !tracker_config_file.empty() ? tracker_config_file : transport_cli.config_file;
  auto config = config_source.empty() ? Result<tracking::TrackerConfig>(tracking::TrackerConfig{})
                                      : tracking::TrackerConfig::from_yaml_file(config_source);
  if (!config) { log().error("{}", config.message()); return 2; }
  if (!mask_file.empty()) config->mask_file = mask_file;
  auto tcfg = transport::resolve_transport(transport_cli);
  if (!tcfg) { log().error("{}", tcfg.message()); return 2; }
  tcfg->participant_name = name;
  auto participant = transport::create_participant(*tcfg);
  if (!participant) { log().error("{}", participant.message()); return 2; }
  auto& part = **participant;

  transport::install_stop_handlers();
  auto health = transport::HealthReporter::create(part, name);
  if (!health) { log().error("{}", health.message()); return 2; }
  auto rig = transport::RigFollower::create(part, health->get());
  auto pub = transport::Publisher<msg::FeatureSet>::create(part, topics::camera_features(camera), "state");
  // Newest wins: a slow tracker drops old images (counted), never blocks the camera.
  auto images = transport::Subscriber<msg::Image>::create(part, topics::camera_image(camera), "sensor",
                                                          {.queue_capacity = 2, .on_message = {}});
  tracker_service::TrackerNode::Options node_options{.camera = camera, .tracker = *config, .stage = name};
  NodeSink sink = transport::health_sink(**health);
  tracker_service::TrackerNode node(std::move(node_options), sink);
  // The latest quota, handed to the node on the processing thread.
  std::mutex quota_mutex;
  std::optional<msg::BudgetQuota> latest_quota;
  auto quotas = transport::Subscriber<msg::BudgetQuota>::create(
      part, topics::kBudgetQuota, "state",
      {.queue_capacity = 1, .on_message = [&](msg::BudgetQuota&& q) {
         std::lock_guard<std::mutex> lock(quota_mutex);
         latest_quota = std::move(q);
       }});
  for (const Status& s : {rig ? ok_status() : Status(rig.error()), pub ? ok_status() : Status(pub.error()),
                          images ? ok_status() : Status(images.error()), quotas ? ok_status() : Status(quotas.error())})
    if (!s) { log().error("{}", s.message()); return 2; }

  log().info("waiting for the rig calibration on {}", topics::kRigCalibration);
  auto snapshot = (*rig)->wait(transport::calibration_wait_limit(calibration_timeout_s));
  if (!snapshot) { (*health)->report_error(snapshot.message()); return 1; }
  if (transport::stop_requested()) return 0;

  std::uint64_t version = 0;
  // A calibration is applied when it comes, not with the next image: setting
  // up a full-size camera (its unprojection) costs ~1 s of CPU, and a
  // tracker that reported OK before that answered its first images seconds
  // late (measured: frame 0 reached the budget manager 2.4-7.7 s after the
  // replay started, and a live run lost its first 19 frames).
  auto apply_rig = [&](const transport::RigSnapshot& snap) {
    version = snap.version;
    if (auto s = node.set_rig(snap.rig); !s) {
      (*health)->set_state(msg::SERVICE_ERROR);
      (*health)->report_error(s.message());
      return;
    }
    // The first frames' buffers (the received image, ORB's scale pyramid,
    // FAST's and KLT's scratch: ~11 MiB at 1616x1232) from pages touched now,
    // after the tracker's own and before it reports ready (common/core/memory.hpp).
    const auto& cam = snap.rig.cameras[camera].camera;
    memory::prefault_heap(8 * static_cast<std::size_t>(cam.width()) * static_cast<std::size_t>(cam.height()));
    (*health)->set_state(msg::SERVICE_OK);
    log().info("tracking camera {} ({}), calibration version {}", camera, snap.rig.cameras[camera].name, version);
  };
  apply_rig(**snapshot);
  while (!transport::stop_requested()) {
    if (const auto snap = (*rig)->latest(); snap && snap->version != version) apply_rig(*snap);  // a new calibration: start afresh
    auto image = (*images)->wait_take(100ms);
    (*health)->set("frames_dropped", (*images)->counters().dropped);
    (*health)->set("decode_errors", (*images)->counters().decode_errors);
    if (!image) continue;
    {
      std::lock_guard<std::mutex> lock(quota_mutex);
      if (latest_quota) node.on_quota(*latest_quota);
      latest_quota.reset();
    }
    const auto bad_before = node.counters().count("bad_images") ? node.counters().at("bad_images") : 0;
    auto out = node.on_image(*image);
    if (!out) continue;
    const auto bad_after = node.counters().count("bad_images") ? node.counters().at("bad_images") : 0;
    if (bad_after == bad_before) (*health)->set_state(msg::SERVICE_OK);
    if (auto s = (*pub)->publish(*out); !s) { (*health)->report_error(s.message()); continue; }
  }
  (*health)->set_state(msg::SERVICE_STOPPING);
  return 0;
}
