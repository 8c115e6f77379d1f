// Health of one service process, published on omnislam/health ("health"
// QoS: reliable, transient local, keep last 1): periodically (default 1 Hz)
// and at once when the state changes. Counters are named totals
// ("frames_in", "bad_images", ...); report_error() keeps the last problem,
// naming the input, for `omnislam status` and the launcher.
//
// A stopping reporter makes sure its last Health (SERVICE_STOPPING) is seen
// by the Health readers of the system, however short the service lived: its
// destructor returns (and the service may delete its participant) only when
//   1. at least `min_visible` has passed since the reporter was created, so a
//      reader that started at about the same moment has had time to discover
//      this participant (a reliable, transient-local writer deleted before any
//      reader matched it delivers nothing: `omnislam status` never showed a
//      10-frame replayer that lived 1.5 s, CI 2026-12-17);
//   2. every Health reader of the other participants it has discovered is
//      matched by its writer; and
//   3. every matched reader acknowledged the last Health;
// and never later than `stop_linger` after the stop began (a stuck or
// incompatible peer cannot hang a stop). A service that lived longer than
// `min_visible` with no Health reader anywhere stops at once, as before.
//
// The linger keeps the participant; it keeps the service's data writers only
// if the service calls stop() before deleting them (the sensor replayer
// does: its calibration, image and scan writers then stay discoverable, and
// the transient-local calibration deliverable, as long as its Health). A
// short-lived service that stops by destroying its writers first is seen by
// a client started beside it only through its Health (issue #18: a 10-frame
// replay whose writers a third reader never discovered, CI 2026-12-18).
// docs/transport.md "Health of a stopping service".
#pragma once

#include <chrono>
#include <condition_variable>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "common/transport/typed.hpp"

namespace omnislam::transport {

class HealthReporter {
 public:
  struct Options {
    std::chrono::milliseconds period{1000};
    std::string topic = "omnislam/health";
    /// Shortest lifetime (from create() to the stop) a reporter gives the
    /// readers to discover it before its last Health; a stop earlier than
    /// that waits for the rest (bounded by stop_linger). Measured on
    /// loopback (tests/transport/test_short_lived): a reader started with
    /// the service got its first Health after 40-390 ms, up to 1.26 s when a
    /// discovery message was lost (Fast DDS repeats its endpoint discovery
    /// every 1 s), across vendors typically 1.1 s: 2.5 s is twice the worst.
    std::chrono::milliseconds min_visible{2500};
    /// Longest time a stop waits in all (for min_visible, the discovered
    /// Health readers to match and to acknowledge the last Health); below
    /// the launcher's default stop_grace_s (5 s).
    std::chrono::milliseconds stop_linger{4000};
  };

  static Result<std::unique_ptr<HealthReporter>> create(Participant& participant,
                                                        const std::string& service,
                                                        Options options);
  static Result<std::unique_ptr<HealthReporter>> create(Participant& participant,
                                                        const std::string& service) {
    return create(participant, service, Options{});
  }
  /// Stops the periodic thread, publishes SERVICE_STOPPING once and waits
  /// (at most Options::stop_linger) until it was delivered (see the top of
  /// this file). Call it before deleting the service's data writers so that
  /// they live as long as the linger; later calls (and the destructor) do
  /// nothing more (a second call returns at once).
  void stop();
  /// stop() if it was not called. The participant must outlive the reporter.
  ~HealthReporter();

  /// Ignored once stop() began: a stopping service stays SERVICE_STOPPING.
  void set_state(msg::ServiceState state);
  void add(const std::string& counter, std::uint64_t n = 1);
  void set(const std::string& counter, std::uint64_t value);
  /// Records the problem (and logs it as a warning); an OK service becomes DEGRADED.
  void report_error(const std::string& message);

  msg::Health snapshot() const;
  Status publish();

 private:
  HealthReporter(Participant& participant, std::unique_ptr<Publisher<msg::Health>> pub,
                 std::string service, Options o);
  void run();
  /// Steps 1-3 of the top of this file, bounded by options_.stop_linger.
  void deliver_last_health();
  /// Health readers of other participants known from discovery.
  int discovered_readers();

  Participant& participant_;
  std::chrono::steady_clock::time_point created_ = std::chrono::steady_clock::now();
  std::unique_ptr<Publisher<msg::Health>> pub_;
  std::string service_;
  std::string host_;
  Options options_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  bool stop_ = false;
  msg::ServiceState state_ = msg::SERVICE_STARTING;
  std::map<std::string, std::uint64_t> counters_;
  std::string last_error_;
  std::int64_t last_error_ns_ = 0;
  std::thread thread_;
};

}  // namespace omnislam::transport
