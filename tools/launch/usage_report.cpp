#include "tools/launch/usage_report.hpp"

#include <sys/resource.h>

#include <algorithm>
#include <cstdio>

namespace omnislam::launch {

namespace {
double mib(std::int64_t kib) { return static_cast<double>(kib) / 1024.0; }
double percent(double cpu_s, double wall_s) { return wall_s > 0 ? 100.0 * cpu_s / wall_s : 0.0; }
double seconds(const timeval& t) { return static_cast<double>(t.tv_sec) + static_cast<double>(t.tv_usec) * 1e-6; }
}  // namespace

LauncherUsage self_usage() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  LauncherUsage u;
  u.user_cpu_s = seconds(ru.ru_utime);
  u.sys_cpu_s = seconds(ru.ru_stime);
  u.peak_rss_kib = ru.ru_maxrss;
  return u;
}

std::string usage_table(const std::vector<ServiceStatus>& services, const LauncherUsage& launcher) {
  std::size_t w = std::string("services total").size();
  for (const auto& s : services) w = std::max(w, s.name.size());
  std::string out;
  char buf[256];
  std::snprintf(buf, sizeof buf, "%-*s %4s %8s %8s %8s %8s %6s %12s\n", static_cast<int>(w), "service", "runs", "cpu_s",
                "user_s", "sys_s", "wall_s", "cpu_%", "peak_rss_mib");
  out += buf;
  double user = 0, sys = 0;
  std::int64_t rss = 0;
  for (const auto& s : services) {
    const ServiceUsage& u = s.usage;
    user += u.user_cpu_s;
    sys += u.sys_cpu_s;
    rss += u.peak_rss_kib;
    std::snprintf(buf, sizeof buf, "%-*s %4d %8.2f %8.2f %8.2f %8.1f %6.1f %12.1f\n", static_cast<int>(w), s.name.c_str(),
                  u.runs, u.cpu_s(), u.user_cpu_s, u.sys_cpu_s, u.wall_s, percent(u.cpu_s(), u.wall_s),
                  mib(u.peak_rss_kib));
    out += buf;
  }
  std::snprintf(buf, sizeof buf, "%-*s %4s %8.2f %8.2f %8.2f %8s %6s %12.1f\n", static_cast<int>(w), "services total", "",
                user + sys, user, sys, "", "", mib(rss));
  out += buf;
  std::snprintf(buf, sizeof buf, "%-*s %4s %8.2f %8.2f %8.2f %8.1f %6.1f %12.1f", static_cast<int>(w), "launcher", "",
                launcher.user_cpu_s + launcher.sys_cpu_s, launcher.user_cpu_s, launcher.sys_cpu_s, launcher.wall_s,
                percent(launcher.user_cpu_s + launcher.sys_cpu_s, launcher.wall_s), mib(launcher.peak_rss_kib));
  out += buf;
  return out;
}

nlohmann::json usage_json(const std::vector<ServiceStatus>& services, const LauncherUsage& launcher) {
  nlohmann::json j;
  j["services"] = nlohmann::json::array();
  double cpu = 0;
  std::int64_t rss = 0;
  for (const auto& s : services) {
    const ServiceUsage& u = s.usage;
    cpu += u.cpu_s();
    rss += u.peak_rss_kib;
    j["services"].push_back({{"name", s.name},
                             {"state", to_string(s.state)},
                             {"exit_code", s.last_exit},
                             {"runs", u.runs},
                             {"ended_runs", u.ended_runs},
                             {"cpu_s", u.cpu_s()},
                             {"user_cpu_s", u.user_cpu_s},
                             {"sys_cpu_s", u.sys_cpu_s},
                             {"wall_s", u.wall_s},
                             {"cpu_percent", percent(u.cpu_s(), u.wall_s)},
                             {"peak_rss_mib", mib(u.peak_rss_kib)}});
  }
  j["total"] = {{"cpu_s", cpu}, {"peak_rss_mib_sum", mib(rss)}};
  const double lcpu = launcher.user_cpu_s + launcher.sys_cpu_s;
  j["launcher"] = {{"cpu_s", lcpu},
                   {"user_cpu_s", launcher.user_cpu_s},
                   {"sys_cpu_s", launcher.sys_cpu_s},
                   {"wall_s", launcher.wall_s},
                   {"cpu_percent", percent(lcpu, launcher.wall_s)},
                   {"peak_rss_mib", mib(launcher.peak_rss_kib)}};
  return j;
}

}  // namespace omnislam::launch
