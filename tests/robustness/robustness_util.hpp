// Helpers of the robustness tests: run an executable and see exactly how it
// ended (exit code, or the signal that killed it), make bad inputs in a
// temporary folder, and a small simulated dataset to damage.
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

namespace omnislam::robustness {

namespace fs = std::filesystem;

/// How a child process ended.
struct Outcome {
  int status = 0;
  bool timed_out = false;
  std::string output;  ///< stdout and stderr, interleaved
  bool signalled() const { return !timed_out && WIFSIGNALED(status); }
  bool exited() const { return !timed_out && WIFEXITED(status); }
  int code() const { return exited() ? WEXITSTATUS(status) : -1; }
  std::string describe() const {
    std::ostringstream s;
    if (timed_out) s << "timed out";
    else if (signalled()) s << "killed by signal " << WTERMSIG(status);
    else s << "exit " << code();
    s << "; output:\n" << output;
    return s.str();
  }
};

struct RunLimits {
  static RunLimits with_timeout(std::chrono::seconds t) {
    RunLimits l;
    l.timeout = t;
    return l;
  }
  std::chrono::seconds timeout{60};
  std::optional<uid_t> as_user;             ///< setuid/setgid before exec (root only)
  std::optional<rlim_t> max_file_bytes;     ///< RLIMIT_FSIZE, with SIGXFSZ ignored (writes fail with EFBIG)
};

/// Runs argv[0] (a path) with stdin from /dev/null; waits up to the timeout
/// (then SIGKILL, timed_out). Nothing but async-signal-safe calls after fork.
inline Outcome run(const std::vector<std::string>& argv, const RunLimits& limits = {},
                   const fs::path& log = {}) {
  static int counter = 0;
  const fs::path log_path = log.empty() ? fs::temp_directory_path() / ("omnislam_robust_" + std::to_string(getpid()) +
                                                                       "_" + std::to_string(counter++) + ".log")
                                        : log;
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const std::string lp = log_path.string();
  const pid_t pid = fork();
  if (pid == 0) {
    const int fd = ::open(lp.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int in = ::open("/dev/null", O_RDONLY);
    if (fd >= 0) {
      dup2(fd, STDOUT_FILENO);
      dup2(fd, STDERR_FILENO);
    }
    if (in >= 0) dup2(in, STDIN_FILENO);
    if (limits.max_file_bytes) {
      signal(SIGXFSZ, SIG_IGN);  // inherited across exec: a write past the limit fails with EFBIG
      rlimit r{*limits.max_file_bytes, *limits.max_file_bytes};
      setrlimit(RLIMIT_FSIZE, &r);
    }
    if (limits.as_user) {
      if (setgid(*limits.as_user) != 0 || setuid(*limits.as_user) != 0) _exit(126);
    }
    execv(args[0], args.data());
    _exit(127);
  }
  Outcome o;
  const auto end = std::chrono::steady_clock::now() + limits.timeout;
  while (true) {
    const pid_t r = waitpid(pid, &o.status, WNOHANG);
    if (r == pid) break;
    if (std::chrono::steady_clock::now() > end) {
      kill(pid, SIGKILL);
      waitpid(pid, &o.status, 0);
      o.timed_out = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  std::ifstream f(log_path);
  std::stringstream ss;
  ss << f.rdbuf();
  o.output = ss.str();
  if (log.empty()) fs::remove(log_path);
  return o;
}

/// A fresh, empty folder for one test (removed at the end unless it failed).
class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = fs::temp_directory_path() /
            ("omnislam_robust_" + std::string(info->test_suite_name()) + "_" + info->name() + "_" +
             std::to_string(getpid()));
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() {
    if (!::testing::Test::HasFailure()) {
      std::error_code ec;
      fs::permissions(path_, fs::perms::owner_all, fs::perm_options::add, ec);
      fs::remove_all(path_, ec);
    }
  }
  const fs::path& path() const { return path_; }
  fs::path operator/(const std::string& p) const { return path_ / p; }

 private:
  fs::path path_;
};

inline std::vector<std::uint8_t> read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::vector<std::uint8_t>(std::istreambuf_iterator<char>(in), {});
}

inline void write_bytes(const fs::path& p, const std::vector<std::uint8_t>& b) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

inline void write_text(const fs::path& p, const std::string& s) {
  std::ofstream out(p, std::ios::trunc);
  out << s;
}

inline std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// The sorted image files of mav0/cam<i>/data of a dataset folder.
inline std::vector<fs::path> camera_images(const fs::path& dataset, int cam) {
  std::vector<fs::path> v;
  for (const auto& e : fs::directory_iterator(dataset / "mav0" / ("cam" + std::to_string(cam)) / "data"))
    v.push_back(e.path());
  std::sort(v.begin(), v.end());
  return v;
}

/// Counts occurrences of `needle` in `hay`.
inline std::size_t count(const std::string& hay, const std::string& needle) {
  std::size_t n = 0;
  for (auto at = hay.find(needle); at != std::string::npos; at = hay.find(needle, at + needle.size())) ++n;
  return n;
}

}  // namespace omnislam::robustness
