// Child processes (multi-process tests, benchmarks, the launcher): spawn with arguments and extra
// environment, capture stdout+stderr to a file, wait with a timeout (the
// child is killed when it overstays), poll the output for a line
// (wait_for_output). A child that cannot start (its log folder is missing,
// the executable is not there) is not started(): error() says why, naming
// the folder or the program, wait() returns kNotStarted and output()
// returns that message.
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace omnislam {

class Child {
 public:
  /// wait() of a child that never started.
  static constexpr int kNotStarted = -3;

  Child(const std::vector<std::string>& argv, const std::vector<std::string>& extra_env,
        const std::string& log_path)
      : log_path_(log_path) {
    if (argv.empty()) {
      error_ = "cannot start a child: no program given";
      return;
    }
    const std::filesystem::path folder = std::filesystem::path(log_path).parent_path();
    std::error_code ec;
    if (!folder.empty() && !std::filesystem::is_directory(folder, ec)) {
      error_ = "cannot start " + argv[0] + ": its log folder " + folder.string() + " does not exist";
      return;
    }
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    std::vector<std::string> env_strings;
    for (char** e = environ; *e; ++e) env_strings.emplace_back(*e);
    for (const auto& e : extra_env) env_strings.push_back(e);
    std::vector<char*> env;
    for (auto& e : env_strings) env.push_back(e.data());
    env.push_back(nullptr);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, log_path.c_str(),
                                     O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&fa, STDOUT_FILENO, STDERR_FILENO);
    // stdin from /dev/null, never closed: a closed fd 0 is handed to the
    // child's first socket, and Cyclone DDS then loses Health samples.
    posix_spawn_file_actions_addopen(&fa, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
    const int rc = posix_spawn(&pid_, args[0], &fa, nullptr, args.data(), env.data());
    if (rc != 0) {
      pid_ = -1;
      error_ = "cannot start " + argv[0] + " (log " + log_path + "): " + std::strerror(rc);
    }
    posix_spawn_file_actions_destroy(&fa);
  }
  ~Child() {
    if (pid_ > 0 && !done_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }
  bool started() const { return pid_ > 0; }
  pid_t pid() const { return pid_; }
  /// Why the child did not start ("" when it did).
  const std::string& error() const { return error_; }
  /// Exit code, or -1 on timeout (child killed) / -2 when killed by a signal /
  /// kNotStarted when it never started (never a wait for, or a kill of, any other process).
  int wait(std::chrono::milliseconds timeout) {
    if (pid_ <= 0) return kNotStarted;
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (true) {
      int status = 0;
      const pid_t r = waitpid(pid_, &status, WNOHANG);
      if (r == pid_) {
        done_ = true;
        if (WIFSIGNALED(status)) signal_ = WTERMSIG(status);
        return WIFEXITED(status) ? WEXITSTATUS(status) : -2;
      }
      if (std::chrono::steady_clock::now() > end) {
        kill(pid_, SIGKILL);
        waitpid(pid_, nullptr, 0);
        done_ = true;
        return -1;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }
  /// The signal that ended the child when wait() returned -2 (SIGSEGV, ...);
  /// 0 otherwise (an exit, still running, or killed by wait()'s timeout).
  int term_signal() const { return signal_; }
  /// Asks the child to stop (SIGTERM).
  void terminate() {
    if (pid_ > 0 && !done_) kill(pid_, SIGTERM);
  }
  /// What the child wrote (stdout and stderr); error() when it never started.
  std::string output() const {
    if (pid_ <= 0) return error_;
    std::ifstream in(log_path_);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }

 private:
  std::string log_path_;
  std::string error_;
  pid_t pid_ = -1;
  bool done_ = false;
  int signal_ = 0;
};

/// Polls `child.output()` every 50 ms until the ECMAScript regular expression
/// `pattern` matches somewhere in it, for at most `timeout` (e.g. a service's
/// "listening on port N" line). Returns the first capture group of the match
/// (the whole match when `pattern` has no group), or nullopt when `timeout`
/// passed without a match. The child is neither stopped nor waited for: one
/// that exits without printing the pattern costs the whole timeout.
/// Throws std::regex_error for a malformed `pattern` (a programmer error).
std::optional<std::string> wait_for_output(const Child& child, const std::string& pattern,
                                           std::chrono::milliseconds timeout);

}  // namespace omnislam
