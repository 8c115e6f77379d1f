// omnislam-record: omnislam topics -> MCAP. Stops cleanly (summary written)
// on SIGINT/SIGTERM; a killed recorder still leaves every chunk written, and
// the open chunk is written every 100 ms.
#include <thread>

#include "common/core/memory.hpp"
#include "common/core/cli.hpp"
#include "common/core/limits.hpp"

#include "common/transport/health.hpp"

#include "common/core/log.hpp"
#include "common/core/time.hpp"
#include "common/transport/cli_options.hpp"
#include "common/transport/service.hpp"
#include "tools/record/recorder.hpp"

using namespace omnislam;

int main(int argc, char** argv) {
  memory::keep_freed_memory();  // before the first image-sized allocation (common/core/memory.hpp)
  record::RecorderConfig c;
  transport::TransportCli tcli;
  std::string compression = "zstd", log_level = "info";
  double chunk_mb = 4.0, chunk_s = 1.0, duration_s = 0;
  CLI::App app{"omnislam-record: record omnislam topics to an MCAP file"};
  app.add_option("output", c.output, "MCAP file to write")->required();
  app.add_option("--topics", c.topics, "topics to record (default: every omnislam topic)");
  app.add_option("--exclude", c.exclude, "topics or patterns not to record, e.g. 'omnislam/cam/<i>/image'");
  app.add_option("--cameras", c.cameras, "camera indices 0..N-1 for per-camera topics when recording all")
      ->check(cli::range(1, 64))->capture_default_str();
  app.add_option("--qos", c.qos, "QoS profile for the data topics instead of each topic's own (e.g. stream)");
  app.add_flag("--ack", c.ack, "publish a FrameAck for every complete frame (lockstep replay -> record)");
  app.add_option("--ack-service", c.ack_service, "service name in the FrameAck")->capture_default_str();
  app.add_option("--ack-after", c.ack_after,
                 "what completes a frame: image | features | depth (a message of that kind from every camera) | "
                 "pose (the frame's RigPose)")
      ->check(CLI::IsMember({"image", "features", "depth", "pose"}))->capture_default_str();
  app.add_option("--ack-topic", c.ack_topic, "FrameAck topic")->capture_default_str();
  app.add_option("--compression", compression, "chunk compression: zstd | lz4 | none")
      ->check(CLI::IsMember({"zstd", "lz4", "none"}))->capture_default_str();
  app.add_option("--chunk-size", chunk_mb, "MB of uncompressed data per chunk")
      ->check(cli::range(0.001, static_cast<double>(limits::kMaxMcapChunkBytes >> 20)))->capture_default_str();
  app.add_option("--chunk-duration", chunk_s, "seconds of log time per chunk (0 = no limit)")
      ->check(cli::at_least(0))->capture_default_str();
  app.add_option("--duration", duration_s, "stop after ... seconds (0 = until SIGINT/SIGTERM)")
      ->check(cli::at_least(0))->capture_default_str();
  cli::add_log_level(app, log_level);
  transport::add_transport_options(app, tcli);
  if (auto rc = cli::parse(app, argc, argv)) return *rc;

  init_logging("record", log_level);
  transport::install_stop_handlers();
  c.mcap.compression = *mcap::parse_compression(compression);
  c.mcap.chunk_size = static_cast<std::uint64_t>(chunk_mb * 1024 * 1024);
  c.mcap.chunk_duration_ns = s_to_ns(chunk_s);
  auto cfg = transport::resolve_transport(tcli);
  if (!cfg) {
    log().error("{}", cfg.message());
    return 2;
  }
  cfg->participant_name = "record";
  auto participant = transport::create_participant(*cfg);
  if (!participant) {
    log().error("{}", participant.message());
    return 2;
  }
  auto rec = record::Recorder::create(**participant, c);
  if (!rec) {
    log().error("{}", rec.message());
    return 2;
  }
  // Health: OK once every reader is up (the launcher starts a lockstep
  // replayer only when every service is ready), with the counts.
  auto health = transport::HealthReporter::create(**participant, "record");
  if (health) (*health)->set_state(msg::SERVICE_OK);
  else log().warn("no Health: {}", health.message());
  log().info("recording {} topics to {}", (*rec)->topics().size(), c.output);
  std::fprintf(stdout, "recording %zu topics\n", (*rec)->topics().size());
  std::fflush(stdout);
  const TimeNs start = steady_now_ns();
  while (!transport::stop_requested()) {
    if (duration_s > 0 && steady_now_ns() - start > s_to_ns(duration_s)) break;
    transport::sleep_unless_stopped(std::chrono::milliseconds(100));
    // The open chunk goes to the file every 100 ms: a kill -9 loses at most
    // the messages of the last 100 ms, never one the Health has counted.
    const auto now_stats = (*rec)->flush();
    if (health) {
      (*health)->set("messages", now_stats.messages);
      (*health)->set("acks", now_stats.acks);
      (*health)->set("write_errors", now_stats.write_errors);
    }
  }
  if (health) (*health)->set_state(msg::SERVICE_STOPPING);
  const Status s = (*rec)->close();
  const auto st = (*rec)->stats();
  for (const auto& [topic, n] : st.per_topic) std::fprintf(stdout, "  %-32s %llu\n", topic.c_str(), static_cast<unsigned long long>(n));
  std::fprintf(stdout, "recorded %llu messages (%llu bytes), %llu acks, to %s\n",
               static_cast<unsigned long long>(st.messages), static_cast<unsigned long long>(st.bytes),
               static_cast<unsigned long long>(st.acks), c.output.c_str());
  if (st.write_errors) {
    log().error("{} message(s) could not be written to {} (first: {}); the file keeps the {} written before",
                st.write_errors, c.output, st.first_write_error, st.messages);
  }
  if (!s) {
    log().error("{}", s.message());
    return 1;
  }
  return st.write_errors ? 1 : 0;
}
