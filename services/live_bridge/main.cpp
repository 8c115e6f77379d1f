// omnislam-live-bridge: the live view (docs/live-view.md). Serves, on one
// TCP port, the Foxglove WebSocket protocol (foxglove.websocket.v1) and a
// built-in web page (GET /), fed by the pipeline's topics: what it reads and
// offers is in bridge.hpp (live::Bridge), the server in ws_server.hpp. This
// file is the service shell: options, the DDS participant, the run loop.
//   out: (DDS) omnislam/health (Health, service "live_bridge")
#include <cstdio>

#include <CLI/CLI.hpp>

#include "common/core/memory.hpp"
#include "common/core/cli.hpp"
#include "common/core/log.hpp"
#include "common/eval/trajectory_io.hpp"
#include "common/transport/cli_options.hpp"
#include "common/transport/health.hpp"
#include "common/transport/service.hpp"
#include "common/transport/topic_registry.hpp"
#include "services/live_bridge/bridge.hpp"
#include "services/live_bridge/web_pages.hpp"
#include "services/live_bridge/ws_server.hpp"

using namespace omnislam;
using namespace std::chrono_literals;

namespace {

struct Options {
  live::ServerOptions server;
  live::BridgeOptions bridge;
  double client_queue_mb = 32;
};

}  // namespace

int main(int argc, char** argv) {
  memory::keep_freed_memory();  // before the first image-sized allocation (common/core/memory.hpp)
  Options o;
  transport::TransportCli tcli;
  std::string log_level = "info";
  int port = o.server.port;
  CLI::App app{"omnislam-live-bridge: the live view. Foxglove WebSocket server (foxglove.websocket.v1) and a "
               "built-in web page on one port, fed by the pipeline's topics (docs/live-view.md)"};
  app.add_option("--port", port, "TCP port of the web page and the WebSocket (0 = any free port; the chosen one is printed)")
      ->check(CLI::Range(0, 65535))->capture_default_str();
  app.add_option("--bind", o.server.bind_address,
                 "address to listen on (127.0.0.1 = this host only; 0.0.0.0 = every interface)")
      ->capture_default_str();
  app.add_option("--max-rate-hz", o.server.max_rate_hz,
                 "per client and channel: at most this many messages per second (0 = every message)")
      ->check(cli::at_least(0))->capture_default_str();
  app.add_option("--client-queue", o.server.queue_messages,
                 "per client: messages queued before one is dropped (a slow client loses messages, images and "
                 "point clouds first and never a channel's newest; it never slows the pipeline)")
      ->check(CLI::Range(1, 1000000))->capture_default_str();
  app.add_option("--client-queue-mb", o.client_queue_mb, "per client: MB queued before a message is dropped")
      ->check(cli::range(0.01, 4096))->capture_default_str();
  app.add_option("--topics", o.bridge.topics,
                 "omnislam topics offered as CDR with their OMG IDL schema; patterns like omnislam/cam/<i>/features "
                 "(default: every topic but omnislam/cam/<i>/image and omnislam/lidar/scan)");
  app.add_option("--thumbnail-width", o.bridge.thumbnail_width, "camera thumbnails (live/cam/<i>/image) at most this wide [px]")
      ->check(CLI::Range(16, 8192))->capture_default_str();
  app.add_option("--thumbnail-hz", o.bridge.thumbnail_hz,
                 "thumbnails per camera and second; a camera's images are read only while a client subscribes to its thumbnails (0 = no thumbnails)")
      ->check(cli::at_least(0))->capture_default_str();
  app.add_option("--aggregate-hz", o.bridge.aggregate_hz, "rate of live/trajectory and live/map (whole path and map each time)")
      ->check(cli::range(0.01, 100))->capture_default_str();
  std::string ground_truth;
  app.add_option("--ground-truth", ground_truth,
                 "reference trajectory (TUM or EuRoC CSV, with time stamps) drawn as live/ground_truth and on the page, "
                 "start-aligned: put onto the estimate at its first metric pose (\"\" = none)");
  app.add_option("--world-frame", o.bridge.world_frame, "frame id of poses, trajectory and map")->capture_default_str();
  app.add_option("--rig-frame", o.bridge.rig_frame, "frame id of the rig (child of live/tf)")->capture_default_str();
  cli::add_log_level(app, log_level);
  transport::add_transport_options(app, tcli);
  if (auto rc = cli::parse(app, argc, argv)) return *rc;
  o.server.port = static_cast<std::uint16_t>(port);
  o.server.queue_bytes = static_cast<std::size_t>(o.client_queue_mb * 1024 * 1024);
  for (const auto& t : o.bridge.topics) {
    if (!topics::find_topic(t) && !topics::find_topic(live::camera_topic(t, 0))) {
      std::fprintf(stderr, "--topics: '%s' is not an omnislam topic (docs/topics.md)\n", t.c_str());
      return 2;
    }
  }

  init_logging("live_bridge", log_level);
  transport::install_stop_handlers();
  auto cfg = transport::resolve_transport(tcli);
  if (!cfg) {
    log().error("{}", cfg.message());
    return 2;
  }
  std::optional<eval::Trajectory> reference;
  if (!ground_truth.empty()) {
    auto t = eval::read_trajectory(ground_truth);
    if (!t) {
      log().error("--ground-truth: {}", t.message());
      return 2;
    }
    if (t->poses.empty() || !t->has_stamps) {
      log().error("--ground-truth: {}: {}", ground_truth, t->poses.empty() ? "no poses" : "no time stamps (KITTI without times)");
      return 2;
    }
    reference = std::move(*t);
  }
  auto server = live::LiveServer::start(o.server, live::web_pages());
  if (!server) {
    log().error("{}", server.message());
    return 2;
  }
  auto shell = transport::open_service(*cfg, "live_bridge");
  if (!shell) {
    log().error("{}", shell.message());
    return 1;
  }
  live::Bridge bridge(*shell->participant, **server, *shell->health, o.bridge);
  if (reference) bridge.set_ground_truth(std::move(*reference));
  if (auto s = bridge.start(); !s) {
    log().error("{}", s.message());
    return 2;
  }
  const std::string host = o.server.bind_address == "0.0.0.0" ? "localhost" : o.server.bind_address;
  std::fprintf(stdout, "live view: http://%s:%u/  (Foxglove: open connection, Foxglove WebSocket, ws://%s:%u)\n",
               host.c_str(), (*server)->port(), host.c_str(), (*server)->port());
  std::fflush(stdout);
  // OK from the start: the bridge serves clients before any calibration.
  shell->health->set_state(msg::SERVICE_OK);
  while (!transport::stop_requested()) {
    bridge.tick();
    transport::sleep_unless_stopped(10ms);
  }
  shell->health->set_state(msg::SERVICE_STOPPING);
  const auto st = (*server)->stats();
  (*server)->stop();
  std::fprintf(stdout, "live bridge: %llu clients, %llu messages sent, %llu dropped (slow clients), %llu throttled\n",
               static_cast<unsigned long long>(st.clients_total), static_cast<unsigned long long>(st.sent),
               static_cast<unsigned long long>(st.dropped), static_cast<unsigned long long>(st.throttled));
  return 0;
}
