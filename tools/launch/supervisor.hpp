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
#include <cstdint>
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

/// CPU time and memory of one service, summed over its runs (restarts
/// included). CPU times come from wait4() of each ended run (a run still
/// going has none yet). Peak RSS: Linux keeps the high-water mark of the
/// memory image a process had before its exec (with posix_spawn or fork:
/// the launcher's) in ru_maxrss (measured: /bin/true spawned by a process
/// holding 300 MiB reports 313 MiB), so ru_maxrss alone can overstate a
/// small child; the supervisor therefore
/// also samples VmHWM of /proc/PID/status (the exec'd image's own peak)
/// every 250 ms while the child runs (and once more before a stop), and uses
/// ru_maxrss only when it exceeds the launcher's peak at the spawn by more
/// than 16 MiB. A peak reached in the last 250 ms of a small child's life can
/// therefore be missed.
struct ServiceUsage {
  double user_cpu_s = 0;            ///< user CPU of the ended runs [s]
  double sys_cpu_s = 0;             ///< system CPU of the ended runs [s]
  std::int64_t peak_rss_kib = 0;    ///< largest resident set of any run [KiB]
  double wall_s = 0;                ///< time the runs were alive [s] (ended runs + the current one)
  int runs = 0;                     ///< started runs
  int ended_runs = 0;               ///< runs reaped with wait4 (their CPU is counted)
  double cpu_s() const { return user_cpu_s + sys_cpu_s; }
};

struct ServiceStatus {
  enum class State { waiting, running, restarting, exited, failed };
  std::string name;
  pid_t pid = -1;       ///< of the current run, -1 when not running
  State state = State::waiting;
  int restarts = 0;     ///< total restarts so far
  int last_exit = 0;    ///< exit code of the last run (128+N when killed by signal N)
  ServiceUsage usage;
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
  /// wait4(): true when the run ended (its rusage is added to the usage).
  bool reap(Proc& p, bool block, int& exit_code);
  void sample_rss(Proc& p);
  void stop_all();

  LaunchPlan plan_;
  SupervisorOptions options_;
  std::ostream* out_;
  std::size_t name_width_ = 0;
  std::vector<std::unique_ptr<Proc>> procs_;
  bool stop_ = false;
};

}  // namespace omnislam::launch
