// omnislam-sensor-replayer: publishes a recorded dataset (EuRoC/KITTI folder
// or MCAP file) on the omnislam topics, in real time x --speed or in
// --lockstep. SIGUSR1 (or a line "p" on stdin) pauses/resumes; SIGINT/SIGTERM stop.
#include <csignal>
#include <cstdio>
#include <iostream>
#include <thread>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "common/core/memory.hpp"
#include "common/core/cli.hpp"
#include "common/core/log.hpp"
#include "common/transport/cli_options.hpp"
#include "common/transport/health.hpp"
#include "common/transport/service.hpp"
#include "services/sensor_replayer/replayer.hpp"

using namespace omnislam;

namespace {
volatile std::sig_atomic_t g_toggle_pause = 0;
void on_usr1(int) { g_toggle_pause = 1; }
}  // namespace

int main(int argc, char** argv) {
  memory::keep_freed_memory();  // before the first image-sized allocation (common/core/memory.hpp)
  replay::ReplayerConfig c;
  transport::TransportCli tcli;
  std::string log_level = "info";
  bool stdin_control = false;
  CLI::App app{"omnislam-sensor-replayer: publish a dataset (EuRoC/KITTI folder, MCAP file) on the omnislam topics"};
  app.add_option("input", c.input, "dataset folder (EuRoC/ASL, KITTI raw drive) or MCAP file")->required();
  app.add_option("--speed", c.speed, "real-time factor (2 = twice as fast); ignored with --lockstep")
      ->check(cli::above(0))->capture_default_str();
  app.add_flag("--lockstep", c.lockstep, "publish frame k+1 only after frame k was acknowledged");
  app.add_option("--ack-count", c.ack_count, "lockstep: services that must acknowledge each frame")->capture_default_str();
  app.add_option("--ack-source", c.ack_source, "lockstep: ack (FrameAck on --ack-topic) | pose (RigPose frame_seq)")
      ->check(CLI::IsMember({"ack", "pose"}))->capture_default_str();
  app.add_option("--ack-topic", c.ack_topic, "lockstep: FrameAck topic")->capture_default_str();
  app.add_option("--ack-timeout", c.ack_timeout_s, "lockstep: seconds to wait for a frame's acknowledgements")->capture_default_str();
  app.add_option("--image-encoding", c.image_encoding, "raw (decode to mono8/rgb8) | png (pass the file bytes)")
      ->check(CLI::IsMember({"raw", "png"}))->capture_default_str();
  app.add_option("--start", c.start_s, "skip the first ... seconds of data")->check(cli::at_least(0))->capture_default_str();
  app.add_option("--end", c.end_s, "stop ... seconds after the first stamp (0 = at the end)")
      ->check(cli::at_least(0))->capture_default_str();
  app.add_flag("--loop", c.loop, "start again at the end (stamps shifted, frame_seq continues)");
  std::vector<std::string> dropout_texts;
  app.add_option("--dropout", dropout_texts, dataset::kDropoutOptionHelp);
  app.add_option("--sensor-qos", c.sensor_qos, "QoS profile of images and scans (default: stream with --lockstep, else sensor)");
  app.add_option("--wait-readers", c.wait_readers, "readers per image topic to wait for before the first frame (default 1 with --lockstep, else 0)");
  app.add_option("--wait-timeout", c.wait_timeout_s, "seconds to wait for readers / acknowledgers at start")->capture_default_str();
  app.add_option("--progress", c.progress_period_s, "seconds between progress lines on stderr (0 = none)")
      ->check(cli::at_least(0))->capture_default_str();
  app.add_option("--read-ahead", c.read_ahead, "events read and decoded ahead of their publish time")->capture_default_str();
  app.add_option("--decode-threads", c.decode_threads, "threads decoding images ahead")->capture_default_str();
  app.add_option("--max-in-flight", c.max_in_flight,
                 "real time: skip the next frame whole at the input when this many frames are published and not yet "
                 "posed (RigPose); 0 = never skip")->capture_default_str();
  app.add_option("--match-settle", c.match_settle_s,
                 "after the readers matched (lockstep or --wait-readers), wait this long [s] before the first frame "
                 "(the readers' side of the match)")->capture_default_str();
  app.add_option("--admission-timeout", c.admission_timeout_s,
                 "real time: a newest pose older than this [s] does not hold frames back")->capture_default_str();
  bool start_paused = false;
  app.add_flag("--start-paused", start_paused,
               "publish the calibration, then wait paused for SIGUSR1 (or 'p') before the first frame "
               "(omnislam-launch resume_when_ready sends it once every other service is ready)");
  app.add_flag("--stdin-control", stdin_control, "read commands from stdin: 'p' pause/resume, 'q' quit");
  cli::add_log_level(app, log_level);
  transport::add_transport_options(app, tcli);
  if (auto rc = cli::parse(app, argc, argv)) return *rc;
  {
    auto d = dataset::parse_dropouts(dropout_texts);
    if (!d) {
      std::fprintf(stderr, "error: --%s\n", d.message().c_str());
      return 2;
    }
    c.dropouts = std::move(*d);
  }

  init_logging("sensor_replayer", log_level);
  transport::install_stop_handlers();
  std::signal(SIGUSR1, on_usr1);
  auto cfg = transport::resolve_transport(tcli);
  if (!cfg) {
    log().error("{}", cfg.message());
    return 2;
  }
  cfg->participant_name = "sensor_replayer";
  auto participant = transport::create_participant(*cfg);
  if (!participant) {
    log().error("{}", participant.message());
    return 2;
  }
  auto health = transport::HealthReporter::create(**participant, "sensor_replayer");
  if (!health) {
    log().error("{}", health.message());
    return 2;
  }
  auto replayer = replay::Replayer::create(**participant, c, health->get());
  if (!replayer) {
    log().error("{}", replayer.message());
    return 2;
  }
  if (start_paused) {
    (*replayer)->set_paused(true);
    log().info("paused before the first frame: SIGUSR1 (or 'p' with --stdin-control) starts the replay");
  }
  std::thread control([&] {
    while (!transport::stop_requested()) {
      if (g_toggle_pause) {
        g_toggle_pause = 0;
        (*replayer)->toggle_pause();
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  });
  std::thread input;
  if (stdin_control) {
    input = std::thread([&] {
      for (std::string line; !transport::stop_requested() && std::getline(std::cin, line);) {
        if (line == "p") (*replayer)->toggle_pause();
        if (line == "q") transport::request_stop();
      }
    });
    input.detach();  // getline cannot be interrupted; the process exits with it blocked
  }
  const Status s = (*replayer)->run();
  const bool stopped = transport::stop_requested();  // by a signal or 'q', not by the end of the data
  transport::request_stop();
  control.join();
  // The Health linger (common/transport/health.hpp) while the replayer and
  // its writers still exist: a client started beside a short replay then
  // discovers the calibration, image and scan writers and receives the
  // calibration, not only the Health (issue #18). Bounded by stop_linger;
  // no wait at all for a replay longer than min_visible with no Health reader.
  (*health)->stop();
  if (!s) {
    log().error("{}", s.message());
    return 1;
  }
  const auto st = (*replayer)->stats();
  if (st.frames == 0 && !stopped) {  // said, not a silent exit 0
    log().error("{}: no frame published{}", c.input,
                c.start_s > 0 ? fmt::format(" (--start {} s is past the end of the data?)", c.start_s) : std::string());
    return 1;
  }
  log().info("done: {} frames, {} images, {} scans, {} ack timeouts, {} bad images, {} frames skipped at the input",
             st.frames, st.images, st.scans, st.ack_timeouts, st.bad_images, st.frames_skipped);
  return 0;
}
