// Runs the services of a LaunchPlan as child processes: each with its
// stdout/stderr on a pipe, printed line by line with the service's name in
// front (and copied to <log_dir>/<name>.log when a log dir is given);
// restarts a service that exits according to its policy, with exponential
// back-off; on stop (SIGINT/SIGTERM, or an `ends_launch` service exiting 0)
// sends SIGTERM to every child, waits `stop_grace_s`, then SIGKILLs what is
// left. Children run in their own process group, so a terminal's Ctrl-C
// reaches the launcher only and the shutdown stays ordered.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <functional>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include "common/core/result.hpp"
#include "tools/launch/launch_file.hpp"

namespace omnislam::launch {

struct SupervisorOptions {
  std::vector<std::string> bin_dirs;  ///< searched (in order) before PATH for executables without '/'
  std::string log_dir;                ///< when set, <log_dir>/<name>.log gets each service's output
  std::ostream* out = nullptr;        ///< prefixed log lines and launcher messages (default std::cout)
  /// For start_when_ready services: is this running service ready (its
  /// Health says OK)? Unset: every running service counts as ready.
  std::function<bool(const struct ServiceStatus&)> is_ready;
};

struct ServiceStatus {
  enum class State { waiting, running, restarting, exited, failed };
  std::string name;
  pid_t pid = -1;       ///< of the current run, -1 when not running
  State state = State::waiting;
  int restarts = 0;     ///< total restarts so far
  int last_exit = 0;    ///< exit code of the last run (128+N when killed by signal N)
};
const char* to_string(ServiceStatus::State s);

class Supervisor {
 public:
  Supervisor(LaunchPlan plan, SupervisorOptions options);
  ~Supervisor();

  /// Finds every executable; the error names the service and where it looked.
  Status resolve();
  /// Runs until a stop is requested (transport::stop_requested()), an
  /// ends_launch service exits 0, or no service is left running or waiting.
  /// Exit code: 0 when every service that ended ended well (a clean
  /// ends_launch run included), 130 after a stop signal, 1 when a service
  /// failed (gave up restarting or exited non-zero with restart: never).
  /// `tick` runs about every 100 ms on this thread (health table, progress).
  int run(const std::function<void()>& tick = {});
  std::vector<ServiceStatus> status() const;
  /// Prints a launcher message ("launch: ...") in the same stream as the logs.
  void say(const std::string& message);

 private:
  struct Proc;
  std::vector<std::string> others_not_ready(const Proc& p) const;
  void start(Proc& p);
  void pump_output(Proc& p, bool flush_partial);
  void on_exit(Proc& p, int exit_code, std::chrono::steady_clock::time_point now);
  void stop_all();

  LaunchPlan plan_;
  SupervisorOptions options_;
  std::ostream* out_;
  std::size_t name_width_ = 0;
  std::vector<std::unique_ptr<Proc>> procs_;
  bool stop_ = false;
};

}  // namespace omnislam::launch
