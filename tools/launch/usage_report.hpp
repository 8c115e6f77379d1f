// The launcher's resource report: CPU seconds and peak RSS per service (from
// wait4() of each run and VmHWM samples, see ServiceUsage), the sum over the
// services and the launcher's own getrusage(RUSAGE_SELF); as a text table
// (printed at the end of a launch) and as JSON (`--usage-json FILE`).
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "tools/launch/supervisor.hpp"

namespace omnislam::launch {

struct LauncherUsage {
  double user_cpu_s = 0, sys_cpu_s = 0;
  std::int64_t peak_rss_kib = 0;
  double wall_s = 0;  ///< launcher lifetime so far [s]
};
/// getrusage(RUSAGE_SELF) of this process; wall_s is left to the caller.
LauncherUsage self_usage();

/// One row per service, then `services total` (CPU summed; RSS = sum of the
/// per-service peaks, an upper bound of the simultaneous total) and
/// `launcher`. Columns: runs, cpu_s, user_s, sys_s, wall_s, cpu_% (cpu / wall), peak_rss_mib.
std::string usage_table(const std::vector<ServiceStatus>& services, const LauncherUsage& launcher);

/// {"services": [{name, state, exit_code, runs, ended_runs, cpu_s, user_cpu_s, sys_cpu_s, wall_s,
///   cpu_percent, peak_rss_mib}], "total": {cpu_s, peak_rss_mib_sum}, "launcher": {...}}
nlohmann::json usage_json(const std::vector<ServiceStatus>& services, const LauncherUsage& launcher);

}  // namespace omnislam::launch
