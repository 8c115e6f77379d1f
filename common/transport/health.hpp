// Health of one service process, published on omnislam/health ("health"
// QoS: reliable, transient local, keep last 1): periodically (default 1 Hz)
// and at once when the state changes. Counters are named totals
// ("frames_in", "bad_images", ...); report_error() keeps the last problem,
// naming the input, for `omnislam status` and the launcher.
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
  };

  static Result<std::unique_ptr<HealthReporter>> create(Participant& participant,
                                                        const std::string& service,
                                                        Options options);
  static Result<std::unique_ptr<HealthReporter>> create(Participant& participant,
                                                        const std::string& service) {
    return create(participant, service, Options{});
  }
  /// Publishes SERVICE_STOPPING once and stops the periodic thread.
  ~HealthReporter();

  void set_state(msg::ServiceState state);
  void add(const std::string& counter, std::uint64_t n = 1);
  void set(const std::string& counter, std::uint64_t value);
  /// Records the problem (and logs it as a warning); an OK service becomes DEGRADED.
  void report_error(const std::string& message);

  msg::Health snapshot() const;
  Status publish();

 private:
  HealthReporter(std::unique_ptr<Publisher<msg::Health>> pub, std::string service, Options o);
  void run();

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
