// omnislam-test-short-lived-service: a service that lives a moment. It creates
// its participant and HealthReporter (as every service shell does), reports
// OK, waits --lifetime-ms and stops: the reporter's stop then publishes
// SERVICE_STOPPING and waits until it was delivered (common/transport/health.hpp).
// For tests/transport/test_short_lived.cpp and for measuring how long that
// stop takes (printed as `stop_ms=...` on stdout).
#include <chrono>
#include <cstdio>
#include <thread>

#include <CLI/CLI.hpp>

#include "common/core/cli.hpp"
#include "common/core/log.hpp"
#include "common/transport/cli_options.hpp"
#include "common/transport/health.hpp"

using namespace omnislam;

int main(int argc, char** argv) {
  std::string service = "short_lived";
  int lifetime_ms = 0;
  transport::TransportCli tcli;
  CLI::App app{"omnislam-test-short-lived-service: report Health, live --lifetime-ms, stop (a test helper)"};
  app.add_option("--service", service, "Health service name")->capture_default_str();
  app.add_option("--lifetime-ms", lifetime_ms, "time between the first Health and the stop [ms]")
      ->check(CLI::Range(0, 600000))->capture_default_str();
  transport::add_transport_options(app, tcli);
  if (auto rc = cli::parse(app, argc, argv)) return *rc;

  init_logging(service, "warn");
  auto cfg = transport::resolve_transport(tcli);
  if (!cfg) {
    std::fprintf(stderr, "%s\n", cfg.message().c_str());
    return 2;
  }
  cfg->participant_name = service;
  auto participant = transport::create_participant(*cfg);
  if (!participant) {
    std::fprintf(stderr, "%s\n", participant.message().c_str());
    return 2;
  }
  auto health = transport::HealthReporter::create(**participant, service);
  if (!health) {
    std::fprintf(stderr, "%s\n", health.message().c_str());
    return 2;
  }
  (*health)->set_state(msg::SERVICE_OK);
  std::this_thread::sleep_for(std::chrono::milliseconds(lifetime_ms));
  const auto t0 = std::chrono::steady_clock::now();
  health->reset();
  const double stop_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::printf("stop_ms=%.1f\n", stop_ms);
  return 0;
}
