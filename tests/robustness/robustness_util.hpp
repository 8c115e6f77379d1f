// Helpers of the robustness tests: run an executable and see exactly how it
// ended (exit code, or the signal that killed it), make bad inputs in a
// temporary folder, and a small simulated dataset to damage.
// Processes are started and waited for by omnislam::Child
// (common/core/subprocess.hpp), as everywhere else in the tests.
#pragma once

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "common/core/subprocess.hpp"

namespace omnislam::robustness {

namespace fs = std::filesystem;

/// How a child process ended.
struct Outcome {
  int exit_code = -1;      ///< its exit code when it exited
  int signal = 0;          ///< the signal that killed it (0: none)
  bool timed_out = false;  ///< killed by run() at the timeout
  bool started = true;     ///< false: it could not be started (output says why)
  std::string output;      ///< stdout and stderr, interleaved
  bool signalled() const { return !timed_out && signal != 0; }
  bool exited() const { return started && !timed_out && signal == 0; }
  int code() const { return exited() ? exit_code : -1; }
  std::string describe() const {
    std::ostringstream s;
    if (!started) s << "not started";
    else if (timed_out) s << "timed out";
    else if (signalled()) s << "killed by signal " << signal;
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
  /// Run as this uid (and gid, no supplementary groups) through setpriv(1): root only.
  std::optional<uid_t> as_user;
  /// RLIMIT_FSIZE through prlimit(1), with SIGXFSZ ignored (writes past it fail with EFBIG).
  std::optional<rlim_t> max_file_bytes;
};

/// Runs argv[0] (a path) as a Child (stdin /dev/null, stdout+stderr to `log`
/// or a temporary file); waits up to the timeout (then SIGKILL, timed_out).
/// The limits are set by util-linux's prlimit and setpriv (Essential in
/// Debian), which exec argv[0] in their own process: the exit code or the
/// signal is argv[0]'s.
inline Outcome run(const std::vector<std::string>& argv, const RunLimits& limits = {},
                   const fs::path& log = {}) {
  static int counter = 0;
  const fs::path log_path = log.empty() ? fs::temp_directory_path() / ("omnislam_robust_" + std::to_string(getpid()) +
                                                                       "_" + std::to_string(counter++) + ".log")
                                        : log;
  std::vector<std::string> cmd;
  if (limits.max_file_bytes) {
    // An ignored signal stays ignored through posix_spawn and exec (so in
    // argv[0]); this test process has no file size limit, so it loses nothing.
    std::signal(SIGXFSZ, SIG_IGN);
    const std::string n = std::to_string(*limits.max_file_bytes);
    cmd = {"/usr/bin/prlimit", "--fsize=" + n + ":" + n, "--"};
  }
  if (limits.as_user) {
    const std::string id = std::to_string(*limits.as_user);
    cmd.insert(cmd.end(), {"/usr/bin/setpriv", "--reuid=" + id, "--regid=" + id, "--clear-groups", "--"});
  }
  cmd.insert(cmd.end(), argv.begin(), argv.end());
  Child child(cmd, {}, log_path.string());
  Outcome o;
  const int rc = child.wait(limits.timeout);
  if (rc == Child::kNotStarted) o.started = false;
  else if (rc == -1) o.timed_out = true;
  else if (rc == -2) o.signal = child.term_signal();
  else o.exit_code = rc;
  o.output = child.output();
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
