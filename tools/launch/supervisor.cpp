#include "tools/launch/supervisor.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <thread>

#include "common/transport/service.hpp"

extern char** environ;

namespace omnislam::launch {

using Clock = std::chrono::steady_clock;

const char* to_string(ServiceStatus::State s) {
  switch (s) {
    case ServiceStatus::State::waiting: return "waiting";
    case ServiceStatus::State::running: return "running";
    case ServiceStatus::State::restarting: return "restarting";
    case ServiceStatus::State::exited: return "exited";
    case ServiceStatus::State::failed: return "failed";
  }
  return "?";
}

struct Supervisor::Proc {
  ServiceSpec spec;
  std::string path;  // resolved executable
  ServiceStatus status;
  int fd = -1;       // read end of the output pipe
  std::string partial;
  std::ofstream log;
  Clock::time_point next_start;
  Clock::time_point started_at;
  int consecutive_restarts = 0;
  bool resumed = false;  // resume_when_ready: SIGUSR1 sent for this run
  std::int64_t launcher_hwm_kib = 0;  // the launcher's VmHWM when this run was spawned
  Clock::time_point last_sample;      // of VmHWM
};

namespace {

/// VmHWM (peak resident set) of a running process [KiB]; 0 when unreadable
/// (gone, a zombie, no /proc). pid <= 0: this process.
std::int64_t vm_hwm_kib(pid_t pid) {
  std::ifstream f(pid > 0 ? "/proc/" + std::to_string(pid) + "/status" : std::string("/proc/self/status"));
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::strtoll(line.c_str() + 6, nullptr, 10);
  return 0;
}

double seconds(const timeval& t) { return static_cast<double>(t.tv_sec) + static_cast<double>(t.tv_usec) * 1e-6; }

}  // namespace

void Supervisor::sample_rss(Proc& p) {
  if (p.status.pid <= 0) return;
  p.last_sample = Clock::now();
  p.status.usage.peak_rss_kib = std::max(p.status.usage.peak_rss_kib, vm_hwm_kib(p.status.pid));
}

bool Supervisor::reap(Proc& p, bool block, int& exit_code) {
  int st = 0;
  rusage ru{};
  if (wait4(p.status.pid, &st, block ? 0 : WNOHANG, &ru) != p.status.pid) return false;
  exit_code = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
  ServiceUsage& u = p.status.usage;
  u.user_cpu_s += seconds(ru.ru_utime);
  u.sys_cpu_s += seconds(ru.ru_stime);
  // ru_maxrss [KiB] is at least the launcher's peak at the spawn (see ServiceUsage); the
  // kernel's RSS counters are approximate, hence the margin.
  constexpr std::int64_t kMarginKib = 16 * 1024;
  if (ru.ru_maxrss > p.launcher_hwm_kib + kMarginKib) u.peak_rss_kib = std::max<std::int64_t>(u.peak_rss_kib, ru.ru_maxrss);
  ++u.ended_runs;
  return true;
}

Supervisor::Supervisor(LaunchPlan plan, SupervisorOptions options)
    : plan_(std::move(plan)), options_(std::move(options)),
      out_(options_.out ? options_.out : &std::cout) {
  const auto t0 = Clock::now();
  for (const auto& s : plan_.services) {
    auto p = std::make_unique<Proc>();
    p->spec = s;
    p->status.name = s.name;
    p->next_start = t0 + std::chrono::duration_cast<Clock::duration>(
                             std::chrono::duration<double>(s.start_delay_s));
    name_width_ = std::max(name_width_, s.name.size());
    procs_.push_back(std::move(p));
  }
}

Supervisor::~Supervisor() {
  for (auto& p : procs_) {
    if (p->status.pid > 0) {
      kill(-p->status.pid, SIGKILL);
      int code = 0;
      reap(*p, true, code);
    }
    if (p->fd >= 0) close(p->fd);
  }
}

void Supervisor::say(const std::string& message) {
  *out_ << "[" << std::string(name_width_ > 6 ? name_width_ - 6 : 0, ' ') << "launch] " << message << "\n";
  out_->flush();
}

Status Supervisor::resolve() {
  namespace fs = std::filesystem;
  std::vector<std::string> path_dirs = options_.bin_dirs;
  if (const char* env_path = std::getenv("PATH")) {
    std::string s = env_path;
    for (std::size_t a = 0, b; a <= s.size(); a = b + 1) {
      b = s.find(':', a);
      if (b == std::string::npos) b = s.size();
      if (b > a) path_dirs.push_back(s.substr(a, b - a));
    }
  }
  for (auto& p : procs_) {
    const std::string& exec = p->spec.exec;
    auto executable = [](const fs::path& f) {
      return fs::is_regular_file(f) && access(f.c_str(), X_OK) == 0;
    };
    if (exec.find('/') != std::string::npos) {
      if (!executable(exec))
        return fail(plan_.source + ": service '" + p->spec.name + "': '" + exec + "' is not an executable file");
      p->path = exec;
      continue;
    }
    for (const auto& d : path_dirs) {
      if (executable(fs::path(d) / exec)) {
        p->path = (fs::path(d) / exec).string();
        break;
      }
    }
    if (p->path.empty()) {
      std::string dirs;
      for (const auto& d : options_.bin_dirs) dirs += d + ", ";
      return fail(plan_.source + ": service '" + p->spec.name + "': executable '" + exec +
                  "' not found in " + dirs + "PATH");
    }
  }
  if (!options_.log_dir.empty()) {
    std::error_code ec;
    fs::create_directories(options_.log_dir, ec);
    if (ec) return fail(options_.log_dir + ": cannot create the log folder: " + ec.message());
  }
  return {};
}

void Supervisor::start(Proc& p) {
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0) {
    say(p.spec.name + ": cannot create a pipe: " + std::strerror(errno));
    p.status.state = ServiceStatus::State::failed;
    return;
  }
  std::vector<std::string> argv{p.path};
  argv.insert(argv.end(), p.spec.args.begin(), p.spec.args.end());
  if (p.spec.pass_transport && !plan_.transport_config.empty()) {
    argv.push_back("--config");
    argv.push_back(plan_.transport_config);
  }
  std::vector<char*> args;
  for (auto& a : argv) args.push_back(a.data());
  args.push_back(nullptr);
  std::vector<std::string> env_strings;
  for (char** e = environ; *e; ++e) {
    const std::string kv = *e;
    const std::string key = kv.substr(0, kv.find('='));
    if (!p.spec.env.count(key)) env_strings.push_back(kv);
  }
  for (const auto& [k, v] : p.spec.env) env_strings.push_back(k + "=" + v);
  std::vector<char*> env;
  for (auto& e : env_strings) env.push_back(e.data());
  env.push_back(nullptr);

  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, fds[1], STDOUT_FILENO);
  posix_spawn_file_actions_adddup2(&fa, fds[1], STDERR_FILENO);
  posix_spawn_file_actions_addopen(&fa, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP | POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF);
  posix_spawnattr_setpgroup(&attr, 0);
  sigset_t none, defaults;
  sigemptyset(&none);
  posix_spawnattr_setsigmask(&attr, &none);
  sigemptyset(&defaults);
  sigaddset(&defaults, SIGINT);
  sigaddset(&defaults, SIGTERM);
  sigaddset(&defaults, SIGPIPE);
  posix_spawnattr_setsigdefault(&attr, &defaults);
  p.launcher_hwm_kib = vm_hwm_kib(0);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, p.path.c_str(), &fa, &attr, args.data(), env.data());
  posix_spawn_file_actions_destroy(&fa);
  posix_spawnattr_destroy(&attr);
  close(fds[1]);
  if (rc != 0) {
    close(fds[0]);
    say(p.spec.name + ": cannot start '" + p.path + "': " + std::strerror(rc));
    p.status.state = ServiceStatus::State::failed;
    return;
  }
  fcntl(fds[0], F_SETFL, fcntl(fds[0], F_GETFL) | O_NONBLOCK);
  p.fd = fds[0];
  p.status.pid = pid;
  p.status.state = ServiceStatus::State::running;
  p.started_at = Clock::now();
  ++p.status.usage.runs;
  sample_rss(p);
  if (!options_.log_dir.empty() && !p.log.is_open())
    p.log.open(std::filesystem::path(options_.log_dir) / (p.spec.name + ".log"), std::ios::app);
  std::string cmd;
  for (const auto& a : argv) cmd += (cmd.empty() ? "" : " ") + a;
  say("started " + p.spec.name + " (pid " + std::to_string(pid) + "): " + cmd);
}

void Supervisor::pump_output(Proc& p, bool flush_partial) {
  if (p.fd < 0) return;
  char buf[8192];
  while (true) {
    const ssize_t n = read(p.fd, buf, sizeof buf);
    if (n > 0) {
      p.partial.append(buf, static_cast<std::size_t>(n));
      continue;
    }
    if (n == 0) {  // every writer closed: the child (and its children) are gone
      close(p.fd);
      p.fd = -1;
      flush_partial = true;
    }
    break;  // EAGAIN or EOF
  }
  const std::string pad(name_width_ - std::min(name_width_, p.spec.name.size()), ' ');
  std::size_t start = 0;
  for (std::size_t nl; (nl = p.partial.find('\n', start)) != std::string::npos; start = nl + 1) {
    const std::string_view line(p.partial.data() + start, nl - start);
    *out_ << "[" << pad << p.spec.name << "] " << line << "\n";
    if (p.log.is_open()) p.log << line << "\n";
  }
  p.partial.erase(0, start);
  if (flush_partial && !p.partial.empty()) {
    *out_ << "[" << pad << p.spec.name << "] " << p.partial << "\n";
    if (p.log.is_open()) p.log << p.partial << "\n";
    p.partial.clear();
  }
  out_->flush();
  if (p.log.is_open()) p.log.flush();
}

void Supervisor::on_exit(Proc& p, int exit_code, Clock::time_point now) {
  pump_output(p, true);
  p.status.pid = -1;
  p.status.last_exit = exit_code;
  const double ran_s = std::chrono::duration<double>(now - p.started_at).count();
  p.status.usage.wall_s += ran_s;
  const std::string how = exit_code >= 128 ? "was killed by signal " + std::to_string(exit_code - 128)
                                           : "exited with code " + std::to_string(exit_code);
  if (stop_) {
    p.status.state = ServiceStatus::State::exited;
    say(p.spec.name + " " + how);
    return;
  }
  const auto& r = p.spec.restart;
  const bool wants_restart = r.mode == RestartPolicy::Mode::always ||
                             (r.mode == RestartPolicy::Mode::on_failure && exit_code != 0);
  if (ran_s >= r.stable_after_s) p.consecutive_restarts = 0;
  if (!wants_restart || p.spec.ends_launch) {
    p.status.state = exit_code == 0 ? ServiceStatus::State::exited : ServiceStatus::State::failed;
    say(p.spec.name + " " + how + (exit_code == 0 ? "" : " (not restarted)"));
    return;
  }
  if (p.consecutive_restarts >= r.max_restarts) {
    p.status.state = ServiceStatus::State::failed;
    say(p.spec.name + " " + how + "; gave up after " + std::to_string(p.consecutive_restarts) + " restarts");
    return;
  }
  const double wait_s = std::min(r.backoff_max_s, r.backoff_initial_s * std::pow(2.0, p.consecutive_restarts));
  ++p.consecutive_restarts;
  ++p.status.restarts;
  p.status.state = ServiceStatus::State::restarting;
  p.next_start = now + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(wait_s));
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f", wait_s);
  say(p.spec.name + " " + how + "; restart " + std::to_string(p.consecutive_restarts) + "/" +
      std::to_string(r.max_restarts) + " in " + buf + " s");
}

void Supervisor::stop_all() {
  stop_ = true;
  for (auto& p : procs_) {
    sample_rss(*p);  // the last look at a peak that may still grow during shutdown
    if (p->status.pid > 0) kill(-p->status.pid, SIGTERM);
    if (p->status.state == ServiceStatus::State::waiting ||
        p->status.state == ServiceStatus::State::restarting)
      p->status.state = ServiceStatus::State::exited;
  }
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                           std::chrono::duration<double>(plan_.stop_grace_s));
  while (true) {
    bool any = false;
    for (auto& p : procs_) {
      if (p->status.pid <= 0) continue;
      pump_output(*p, false);
      int code = 0;
      if (reap(*p, false, code)) {
        on_exit(*p, code, Clock::now());
      } else {
        sample_rss(*p);
        any = true;
      }
    }
    if (!any) break;
    if (Clock::now() > deadline) {
      for (auto& p : procs_) {
        if (p->status.pid <= 0) continue;
        say(p->spec.name + " did not stop within " + std::to_string(plan_.stop_grace_s) + " s: SIGKILL");
        kill(-p->status.pid, SIGKILL);
        int code = 0;
        reap(*p, true, code);
        on_exit(*p, 128 + SIGKILL, Clock::now());
      }
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  for (auto& p : procs_) pump_output(*p, true);
}

std::vector<std::string> Supervisor::others_not_ready(const Proc& p) const {
  std::vector<std::string> not_ready;
  for (const auto& q : procs_) {
    if (q.get() == &p || q->spec.start_when_ready || q->spec.resume_when_ready) continue;
    const auto qs = q->status.state;
    const bool pending = qs == ServiceStatus::State::waiting || qs == ServiceStatus::State::restarting;
    const bool running = qs == ServiceStatus::State::running;
    if (pending || (running && options_.is_ready && !options_.is_ready(q->status))) not_ready.push_back(q->spec.name);
  }
  return not_ready;
}

int Supervisor::run(const std::function<void()>& tick) {
  bool ended_by_service = false;
  std::optional<Clock::time_point> end_at;  // an ends_launch service ended: stop everything then
  auto last_tick = Clock::now();
  while (true) {
    if (transport::stop_requested()) {
      say("stop requested: stopping every service");
      stop_all();
      return 130;
    }
    const auto now = Clock::now();
    for (auto& p : procs_) {
      const auto s = p->status.state;
      if (!((s == ServiceStatus::State::waiting || s == ServiceStatus::State::restarting) && now >= p->next_start))
        continue;
      if (p->spec.start_when_ready && s == ServiceStatus::State::waiting) {
        const std::vector<std::string> not_ready = others_not_ready(*p);
        if (!not_ready.empty()) {
          const double waited = std::chrono::duration<double>(now - p->next_start).count();
          if (waited < p->spec.ready_timeout_s) continue;
          std::string names;
          for (const auto& n : not_ready) names += (names.empty() ? "" : ", ") + n;
          char buf[32];
          std::snprintf(buf, sizeof buf, "%g", p->spec.ready_timeout_s);
          say("warning: starting " + p->spec.name + " after " + buf + " s although not ready: " + names);
        } else {
          say(p->spec.name + ": every other service is ready");
        }
      }
      start(*p);
      p->resumed = false;
    }
    // resume_when_ready: SIGUSR1 once the others are ready (or the wait ran out).
    for (auto& p : procs_) {
      if (!p->spec.resume_when_ready || p->resumed || p->status.state != ServiceStatus::State::running) continue;
      const std::vector<std::string> not_ready = others_not_ready(*p);
      if (!not_ready.empty()) {
        if (std::chrono::duration<double>(now - p->started_at).count() < p->spec.ready_timeout_s) continue;
        std::string names;
        for (const auto& n : not_ready) names += (names.empty() ? "" : ", ") + n;
        char buf[32];
        std::snprintf(buf, sizeof buf, "%g", p->spec.ready_timeout_s);
        say("warning: resuming " + p->spec.name + " after " + buf + " s although not ready: " + names);
      } else {
        say(p->spec.name + ": every other service is ready: resuming it (SIGUSR1)");
      }
      kill(p->status.pid, SIGUSR1);
      p->resumed = true;
    }
    std::vector<pollfd> fds;
    std::vector<Proc*> owners;
    for (auto& p : procs_) {
      if (p->fd < 0) continue;
      fds.push_back({p->fd, POLLIN, 0});
      owners.push_back(p.get());
    }
    if (!fds.empty()) {
      poll(fds.data(), fds.size(), 50);
      for (std::size_t i = 0; i < fds.size(); ++i)
        if (fds[i].revents) pump_output(*owners[i], false);
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    for (auto& p : procs_) {
      if (p->status.pid <= 0) continue;
      int code = 0;
      if (!reap(*p, false, code)) {
        if (Clock::now() - p->last_sample >= std::chrono::milliseconds(250)) sample_rss(*p);
        continue;
      }
      on_exit(*p, code, Clock::now());
      if (p->spec.ends_launch) {
        ended_by_service = true;
        if (code == 0 && p->spec.end_delay_s > 0) {
          char buf[32];
          std::snprintf(buf, sizeof buf, "%g", p->spec.end_delay_s);
          say(p->spec.name + " ended the launch: stopping every service in " + buf + " s (end_delay_s)");
          end_at = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                      std::chrono::duration<double>(p->spec.end_delay_s));
        } else {
          say(p->spec.name + " ended the launch: stopping every service");
          end_at = Clock::now();
        }
      }
    }
    if (end_at && Clock::now() >= *end_at) {
      stop_all();
      break;
    }
    if (tick && Clock::now() - last_tick >= std::chrono::milliseconds(100)) {
      tick();
      last_tick = Clock::now();
    }
    const bool anything_left = std::any_of(procs_.begin(), procs_.end(), [](const auto& p) {
      const auto s = p->status.state;
      return s == ServiceStatus::State::waiting || s == ServiceStatus::State::running ||
             s == ServiceStatus::State::restarting;
    });
    if (!anything_left) {
      if (end_at) stop_all();
      break;
    }
  }
  // 0 only when every service that ended, ended well.
  for (const auto& p : procs_) {
    if (p->status.state == ServiceStatus::State::failed) return 1;
    if (ended_by_service && p->spec.ends_launch && p->status.last_exit != 0) return 1;
  }
  return 0;
}

std::vector<ServiceStatus> Supervisor::status() const {
  std::vector<ServiceStatus> out;
  const auto now = Clock::now();
  for (const auto& p : procs_) {
    out.push_back(p->status);
    if (p->status.pid > 0) out.back().usage.wall_s += std::chrono::duration<double>(now - p->started_at).count();
  }
  return out;
}

}  // namespace omnislam::launch
