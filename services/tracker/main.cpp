// omnislam-tracker --camera <i>: the feature tracker of one camera as a DDS
// service (docs/tracker.md). Waits for the rig calibration, then for every
// image on omnislam/cam/<i>/image publishes a FeatureSet on
// omnislam/cam/<i>/features (the image's trace carried over, stage
// "tracker<i>" added), obeying the latest quota for camera i from
// omnislam/budget/quota (else tracker.default_quota). A bad image gets a
// Health warning and an empty FeatureSet; the service goes on.
#include <atomic>
#include <optional>

#include <CLI/CLI.hpp>

#include "common/core/log.hpp"
#include "common/msg/trace.hpp"
#include "common/msg/validate.hpp"
#include "common/transport/cli_options.hpp"
#include "common/transport/health.hpp"
#include "common/transport/service.hpp"
#include "common/transport/topics.hpp"
#include "fusion/tracking/tracker.hpp"
#include "services/tracker/feature_msg.hpp"
#include "services/tracker/image_decode.hpp"

using namespace omnislam;
using namespace std::chrono_literals;

int main(int argc, char** argv) {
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
  app.add_option("--log-level", log_level, "trace | debug | info | warn | error | off");
  transport::add_transport_options(app, transport_cli);
  CLI11_PARSE(app, argc, argv);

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
  std::atomic<std::int64_t> quota{-1};  // latest quota for this camera, -1 = none yet
  auto quotas = transport::Subscriber<msg::BudgetQuota>::create(
      part, topics::kBudgetQuota, "state",
      {.queue_capacity = 1, .on_message = [&quota, camera](msg::BudgetQuota&& q) {
         for (const auto& c : q.quotas())
           if (static_cast<int>(c.camera_index()) == camera) quota = c.quota();
       }});
  for (const Status& s : {rig ? ok_status() : Status(rig.error()), pub ? ok_status() : Status(pub.error()),
                          images ? ok_status() : Status(images.error()), quotas ? ok_status() : Status(quotas.error())})
    if (!s) { log().error("{}", s.message()); return 2; }

  log().info("waiting for the rig calibration on {}", topics::kRigCalibration);
  auto snapshot = (*rig)->wait(calibration_timeout_s > 0 ? std::chrono::milliseconds(static_cast<long>(calibration_timeout_s * 1000))
                                                        : std::chrono::hours(24 * 365));
  if (!snapshot) { (*health)->report_error(snapshot.message()); return 1; }
  if (transport::stop_requested()) return 0;

  std::optional<tracking::Tracker> tracker;
  std::uint64_t version = 0;
  std::uint64_t last_image_seq = 0;
  bool have_image = false;
  (*health)->set_state(msg::SERVICE_OK);
  while (!transport::stop_requested()) {
    auto image = (*images)->wait_take(100ms);
    (*health)->set("frames_dropped", (*images)->counters().dropped);
    (*health)->set("decode_errors", (*images)->counters().decode_errors);
    if (!image) continue;
    (*health)->add("frames_in");
    const auto snap = (*rig)->latest();
    if (snap->version != version) {  // first calibration, or a new one: start afresh
      version = snap->version;
      tracker.reset();
      if (camera >= static_cast<int>(snap->rig.cameras.size())) {
        (*health)->set_state(msg::SERVICE_ERROR);
        (*health)->report_error(fmt::format("{}: camera {} is not in the rig calibration ({} cameras)",
                                            topics::kRigCalibration, camera, snap->rig.cameras.size()));
      } else if (auto t = tracking::Tracker::create(snap->rig.cameras[camera].camera, camera, *config); !t) {
        (*health)->set_state(msg::SERVICE_ERROR);
        (*health)->report_error(t.message());
      } else {
        tracker.emplace(std::move(*t));
        log().info("tracking camera {} ({}), calibration version {}", camera, snap->rig.cameras[camera].name, version);
      }
    }
    if (!tracker) continue;
    // The same image twice (a lockstep resend): answered once.
    if (have_image && image->image_seq() == last_image_seq) { (*health)->add("duplicate_images"); continue; }
    have_image = true;
    last_image_seq = image->image_seq();

    const std::string what = topics::camera_image(camera);
    const std::int64_t q = quota.load();
    const std::uint32_t use_quota = q >= 0 ? static_cast<std::uint32_t>(q) : static_cast<std::uint32_t>(config->default_quota);
    msg::FeatureSet out;
    Status input = ok_status();
    if (static_cast<int>(image->camera_index()) != camera) {
      input = fail(fmt::format("{}: camera_index {} on the topic of camera {}", what, image->camera_index(), camera));
    } else if (auto gray = tracker_service::decode_gray(*image, what); !gray) {
      input = gray.error();
    } else if (auto frame = tracker->process(*gray, image->trace().exposure_ns(), use_quota); !frame) {
      input = frame.error().context(what);
    } else {
      out = tracker_service::to_msg(*frame, image->trace());
      (*health)->set("features_published", frame->features.size());
      (*health)->set("features_live", frame->num_candidates);
      (*health)->set("last_total_us", static_cast<std::uint64_t>(frame->timings.total_ms * 1000));
    }
    if (!input) {  // bad image
      (*health)->add("bad_images");
      (*health)->report_error(input.message());
      out = tracker_service::empty_feature_set(image->trace(), camera, tracker->camera().width(),
                                               tracker->camera().height(), use_quota);
    } else {
      (*health)->set_state(msg::SERVICE_OK);
    }
    msg::add_stage(out.trace(), name);
    if (auto s = (*pub)->publish(out); !s) { (*health)->report_error(s.message()); continue; }
    (*health)->add("frames_out");
  }
  (*health)->set_state(msg::SERVICE_STOPPING);
  return 0;
}
