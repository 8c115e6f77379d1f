// omnislam-pose-optimiser: the rig pose and a local map from the selected features.
//   in:  omnislam/rig/calibration (RigCalibration, "calibration"), omnislam/budget/selected (SelectedFeatures, "state")
//   out: per frame, in this order: omnislam/optimiser/feedback (TrackingFeedback), omnislam/rig/pose (RigPose),
//        then omnislam/rig/keyframe (Keyframe) and omnislam/map/points (MapPoints) when they change (all "state");
//        omnislam/health (Health)
// Settings: the `optimiser:` section of --optimiser-config (default: the --config file); docs/pose-optimiser.md.
// Restart: the node's continuity state goes to --state-file after every frame (before its outputs are
// published) and is read back at start (docs/pose-optimiser.md, "Restart: continuing the trajectory").
#include <filesystem>

#include <CLI/CLI.hpp>

#include "common/core/memory.hpp"
#include "common/core/log.hpp"
#include "common/transport/cli_options.hpp"
#include "common/transport/health.hpp"
#include "common/transport/service.hpp"
#include "common/transport/topics.hpp"
#include "common/transport/typed.hpp"
#include "fusion/estimation/odometry_config.hpp"
#include "services/pose_optimiser/optimiser_node.hpp"

using namespace omnislam;
using namespace std::chrono_literals;

namespace {

template <class T>
std::unique_ptr<transport::Publisher<T>> publisher(transport::Participant& p, const std::string& topic) {
  auto pub = transport::Publisher<T>::create(p, topic, "state");
  if (!pub) {
    log().error("{}", pub.error().message);
    return nullptr;
  }
  return std::move(*pub);
}

}  // namespace

int main(int argc, char** argv) {
  memory::keep_freed_memory();  // before the first image-sized allocation (common/core/memory.hpp)
  CLI::App app{"omnislam-pose-optimiser: rig pose, keyframes and a local map from the selected features"};
  transport::TransportCli tcli;
  transport::add_transport_options(app, tcli);
  std::string optimiser_config;
  std::uint32_t map_snapshot_every = optimiser::OptimiserNode::Options{}.map_snapshot_every;
  std::size_t queue = 256;
  double calibration_timeout_s = 0;
  std::string log_level = "info";
  std::string state_file;
  double state_max_age_s = 30;
  std::string session;
  double resume_max_gap_s = optimiser::OptimiserNode::Options{}.resume_max_gap_s;
  app.add_option("--optimiser-config", optimiser_config,
                 "YAML file with an optimiser: section (odometry options, docs/estimation.md); default: the --config file");
  app.add_option("--map-snapshot-every", map_snapshot_every,
                 "MapPoints: a full snapshot every N map versions, deltas in between (>= 1; 1 = always full)")
      ->capture_default_str();
  app.add_option("--queue", queue, "SelectedFeatures waiting to be processed at most; older ones are dropped and counted (frames_dropped)")
      ->capture_default_str();
  app.add_option("--calibration-timeout-s", calibration_timeout_s, "give up waiting for the calibration (0 = never) [s]");
  app.add_option("--state-file", state_file,
                 "continuity state for a restarted process, written every frame, removed on a clean stop "
                 "(default: <temp dir>/omnislam-pose-optimiser-domain<N>.state; 'none': off)");
  app.add_option("--state-max-age-s", state_max_age_s,
                 "a state file written longer ago than this at start is an earlier run's: not continued [s]")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--session", session,
                 "the run this process belongs to: a state file of another session is not continued "
                 "(default: the parent process, its pid and start time: kept by a launcher's restart)");
  app.add_option("--resume-max-gap-s", resume_max_gap_s,
                 "continue the saved state only if the first frame's stamp is within this of its last one [s]")
      ->capture_default_str();
  app.add_option("--log-level", log_level, "trace|debug|info|warn|error")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  init_logging("pose_optimiser", log_level);
  transport::install_stop_handlers();

  optimiser::OptimiserNode::Options options;
  if (optimiser_config.empty()) optimiser_config = tcli.config_file;
  if (!optimiser_config.empty()) {
    auto o = estimation::odometry_options_from_yaml_file(optimiser_config);
    if (!o) {
      log().error("{}", o.error().message);
      return 2;
    }
    options.odometry = *o;
  }
  options.map_snapshot_every = map_snapshot_every;
  options.resume_max_gap_s = resume_max_gap_s;
  if (session.find_first_of(" \t\r\n") != std::string::npos) {
    log().error("--session: '{}' must not contain whitespace", session);
    return 2;
  }
  if (auto s = options.validate(); !s) {
    log().error("{}", s.message());
    return 2;
  }
  auto cfg = transport::resolve_transport(tcli);
  if (!cfg) {
    log().error("{}", cfg.error().message);
    return 2;
  }
  auto shell = transport::open_service(*cfg, "pose_optimiser");
  if (!shell) {
    log().error("{}", shell.error().message);
    return 1;
  }
  transport::Participant& part = *shell->participant;
  transport::HealthReporter& h = *shell->health;
  NodeSink sink = transport::health_sink(h);
  optimiser::OptimiserNode node(options, sink);
  std::error_code fs_error;  // the filesystem calls below never throw
  if (state_file.empty()) {
    std::filesystem::path tmp = std::filesystem::temp_directory_path(fs_error);
    if (fs_error) tmp = "/tmp";
    state_file = (tmp / ("omnislam-pose-optimiser-domain" + std::to_string(cfg->domain_id) + ".state")).string();
  }
  if (state_file == "none") state_file.clear();
  if (session.empty()) session = optimiser::parent_process_session();
  if (!state_file.empty() && std::filesystem::exists(state_file, fs_error)) {
    auto saved = optimiser::read_resume_state(state_file);
    if (!saved) {
      log().warn("{}; starting a new trajectory", saved.error().message);
    } else if (auto age = optimiser::check_resume_start(*saved, session, now_ns(), state_max_age_s); !age) {
      log().info("{}: not continued: {}; starting a new trajectory", state_file, age.message());
    } else {
      log().info("{}: continuing frame {}'s pose (exposure {} ns) if the first frame is within {} s of it",
                 state_file, saved->last_frame_seq, saved->last_stamp_ns, options.resume_max_gap_s);
      node.resume(std::move(*saved));
    }
  }
  std::uint64_t state_write_errors = 0;
  auto save_state = [&] {
    if (state_file.empty()) return;
    auto s = node.resume_state();
    if (!s) return;
    s->written_unix_ns = now_ns();
    s->session = session;
    if (auto w = optimiser::write_resume_state(state_file, *s); !w) {
      if (state_write_errors++ == 0) h.report_error(w.message() + " (a restart will start a new trajectory)");
      h.set("state_write_errors", state_write_errors);
    }
  };

  // Publishers before the calibration wait, so that a lockstep replayer
  // sees the pose writer when it starts.
  auto feedback_pub = publisher<msg::TrackingFeedback>(part, topics::kTrackingFeedback);
  auto pose_pub = publisher<msg::RigPose>(part, topics::kRigPose);
  auto keyframe_pub = publisher<msg::Keyframe>(part, topics::kKeyframe);
  auto map_pub = publisher<msg::MapPoints>(part, topics::kMapPoints);
  if (!feedback_pub || !pose_pub || !keyframe_pub || !map_pub) return 1;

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
  std::uint64_t version = 0;
  auto apply_rig = [&](const transport::RigSnapshot& snap) {
    version = snap.version;
    if (auto s = node.set_rig(snap.rig); !s) {
      h.report_error(s.message());
      if (!node.ready()) h.set_state(msg::SERVICE_ERROR);
      return;
    }
    h.set_state(msg::SERVICE_OK);
    log().info("calibration v{} '{}': {} cameras", snap.version, snap.msg.rig_name().to_string(), snap.rig.cameras.size());
  };
  apply_rig(**first);

  transport::Subscriber<msg::SelectedFeatures>::Options so;
  so.queue_capacity = std::max<std::size_t>(1, queue);
  auto sub = transport::Subscriber<msg::SelectedFeatures>::create(part, topics::kSelectedFeatures, "state", so);
  if (!sub) {
    log().error("{}", sub.error().message);
    return 1;
  }

  auto publish = [&h](auto& pub, const auto& message) {
    if (auto s = pub->publish(message); !s) h.report_error(s.message());
  };
  std::uint64_t dropped = 0, decode_errors = 0;
  while (!transport::stop_requested()) {
    if (auto snap = (*rigs)->latest(); snap && snap->version != version) apply_rig(*snap);
    const auto c = (*sub)->counters();
    if (c.dropped != dropped) {
      h.set("frames_dropped", c.dropped);
      h.report_error(std::string(topics::kSelectedFeatures) + ": " + std::to_string(c.dropped - dropped) +
                     " frames dropped (queue of " + std::to_string(so.queue_capacity) + " full)");
      dropped = c.dropped;
    }
    if (c.decode_errors != decode_errors) {
      h.set("decode_errors", c.decode_errors);
      h.report_error((*sub)->last_error());
      decode_errors = c.decode_errors;
    }
    auto m = (*sub)->wait_take(20ms);
    if (!m) continue;
    auto out = node.on_selected(*m);
    if (!out) continue;
    save_state();  // before publishing: a kill in between loses this pose rather than posing it twice
    // Feedback first (the budget manager needs frame k's before frame k+1),
    // then the pose (the lockstep replayer acknowledges on it).
    publish(feedback_pub, out->feedback);
    publish(pose_pub, out->pose);
    if (out->keyframe) publish(keyframe_pub, *out->keyframe);
    if (out->map_points) publish(map_pub, *out->map_points);
    if (out->state_changed) {  // a loss was warned by the node (Health DEGRADED); tracking again: OK
      const auto s = out->pose.state();
      if (s == msg::TRACKING_METRIC || s == msg::TRACKING_UP_TO_SCALE || s == msg::TRACKING_RELOCALISED) {
        log().info("{}", out->note);
        h.set_state(msg::SERVICE_OK);
      }
    }
  }
  h.set_state(msg::SERVICE_STOPPING);
  if (!state_file.empty()) {  // a clean stop ends the trajectory: a later start is a new run
    std::filesystem::remove(state_file, fs_error);
  }
  log().info("stopping");
  return 0;
}
