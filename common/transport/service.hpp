// What every service shell needs besides its fusion class: a stop flag set
// by SIGINT/SIGTERM, and the rig calibration it works with.
//
//   install_stop_handlers();
//   auto rig = RigFollower::create(*participant, health.get());
//   auto snapshot = (*rig)->wait(std::chrono::seconds(30));   // blocks for the first one
//   while (!stop_requested()) { ... (*rig)->latest() ... }
//
// The calibration topic is reliable and transient local, so a service that
// starts after the replayer still receives it. A new valid calibration
// replaces the old one (its version increments); an invalid one is reported
// to Health, logged, and ignored: the service goes on with the last good one.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>

#include "common/camera/rig.hpp"
#include "common/core/node_sink.hpp"
#include "common/core/result.hpp"
#include "common/transport/config.hpp"
#include "common/transport/health.hpp"
#include "common/transport/typed.hpp"

namespace omnislam::transport {

/// SIGINT and SIGTERM set the stop flag (idempotent; async-signal-safe).
void install_stop_handlers();
bool stop_requested();
/// Sets the stop flag from code (tests, a fatal condition in a service).
void request_stop();
/// Clears the stop flag (tests; a tool that runs several sessions in one process).
void clear_stop_request();
/// Sleeps up to `d`, returning early (false) when a stop was requested.
bool sleep_unless_stopped(std::chrono::milliseconds d);

/// A service's participant (named `name`) and its Health reporter.
struct ServiceShell {
  std::unique_ptr<Participant> participant;
  std::unique_ptr<HealthReporter> health;
};
/// Errors: the participant or the Health writer cannot be created (the message says why).
Result<ServiceShell> open_service(TransportConfig config, const std::string& name);

/// A NodeSink reporting to `health`: count adds, gauge sets, warn is report_error, info is logged.
NodeSink health_sink(HealthReporter& health);

/// The limit for the first calibration wait: timeout_s > 0 s, else "forever" (a year).
std::chrono::milliseconds calibration_wait_limit(double timeout_s);

struct RigSnapshot {
  msg::RigCalibration msg;
  Rig rig;
  /// 1 for the first valid calibration, +1 for every later one.
  std::uint64_t version = 0;
};

class RigFollower {
 public:
  struct Options {
    std::string topic = "omnislam/rig/calibration";
    std::string qos_profile = "calibration";
  };

  static Result<std::unique_ptr<RigFollower>> create(Participant& participant,
                                                     HealthReporter* health, Options options);
  static Result<std::unique_ptr<RigFollower>> create(Participant& participant,
                                                     HealthReporter* health = nullptr) {
    return create(participant, health, Options{});
  }
  ~RigFollower();

  /// Blocks until a valid calibration is there, a stop is requested or the
  /// timeout passes (then an error naming the topic).
  Result<std::shared_ptr<const RigSnapshot>> wait(std::chrono::milliseconds timeout);
  /// The latest valid calibration, or nullptr before the first one.
  std::shared_ptr<const RigSnapshot> latest() const;
  /// Calibrations received that failed validation.
  std::uint64_t rejected() const;

 private:
  RigFollower(HealthReporter* health, std::string topic);
  void on_calibration(msg::RigCalibration&& m);

  HealthReporter* health_;
  std::string topic_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::shared_ptr<const RigSnapshot> latest_;
  std::uint64_t rejected_ = 0;
  std::unique_ptr<Subscriber<msg::RigCalibration>> sub_;  // last: stops callbacks first
};

}  // namespace omnislam::transport
