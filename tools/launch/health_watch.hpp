// The launcher's view of Health (omnislam/health): the newest report of each
// process, matched to the launched services by pid, a status table, and a
// warning when a running service has sent no Health for too long.
#pragma once

#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "common/transport/typed.hpp"
#include "tools/launch/supervisor.hpp"

namespace omnislam::launch {

class HealthWatch {
 public:
  static Result<std::unique_ptr<HealthWatch>> create(transport::Participant& participant);

  /// The newest Health of a pid, if any arrived.
  std::optional<msg::Health> of_pid(long pid) const;
  /// One line per service: name, process state, Health state, restarts, counters, last error.
  std::string table(const std::vector<ServiceStatus>& services) const;
  /// Names of running services (started more than `timeout_s` ago) whose last
  /// Health is older than timeout_s, or that never sent one.
  std::vector<std::string> silent(const std::vector<ServiceStatus>& services, double timeout_s);

 private:
  HealthWatch() = default;
  void on_health(msg::Health&& h);

  struct Seen {
    msg::Health health;
    std::int64_t received_ns = 0;
  };
  mutable std::mutex mutex_;
  std::map<long, Seen> by_pid_;
  std::map<long, std::int64_t> first_seen_running_ns_;
  std::unique_ptr<transport::Subscriber<msg::Health>> sub_;
};

}  // namespace omnislam::launch
