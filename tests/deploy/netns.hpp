// Two Linux network namespaces joined by a veth pair, for multi-host tests
// on one machine. Addresses come from the 198.18.0.0/15 benchmarking range
// and exist only on the veth ends inside the namespaces: nothing is routed
// anywhere else. Created by the test (root / CAP_NET_ADMIN needed) and
// removed when the object goes (the veth pair goes with its namespaces).
#pragma once

#include <unistd.h>

#include <filesystem>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "common/core/subprocess.hpp"

namespace omnislam::fixtures {

class NetnsPair {
 public:
  static constexpr const char* kAddrA = "198.18.0.1";
  static constexpr const char* kAddrB = "198.18.0.2";

  NetnsPair() {
    const std::string tag = std::to_string(getpid() % 100000);
    ns_a_ = "omnislam_a_" + tag;
    ns_b_ = "omnislam_b_" + tag;
    const std::string veth_a = "osva" + tag, veth_b = "osvb" + tag;  // <= 15 characters
    for (const char* p : {"/usr/sbin/ip", "/sbin/ip", "/usr/bin/ip", "/bin/ip"})
      if (std::filesystem::exists(p)) ip_ = p;
    if (ip_.empty()) {
      error_ = "the 'ip' tool (iproute2) is not installed";
      return;
    }
    const std::vector<std::vector<std::string>> steps = {
        {"netns", "add", ns_a_},
        {"netns", "add", ns_b_},
        {"link", "add", veth_a, "netns", ns_a_, "type", "veth", "peer", "name", veth_b, "netns", ns_b_},
        {"-n", ns_a_, "addr", "add", std::string(kAddrA) + "/30", "dev", veth_a},
        {"-n", ns_b_, "addr", "add", std::string(kAddrB) + "/30", "dev", veth_b},
        {"-n", ns_a_, "link", "set", veth_a, "up"},
        {"-n", ns_b_, "link", "set", veth_b, "up"},
        {"-n", ns_a_, "link", "set", "lo", "up"},
        {"-n", ns_b_, "link", "set", "lo", "up"},
    };
    for (const auto& s : steps) {
      std::string out;
      if (!run(s, &out)) {
        std::string cmd = "ip";
        for (const auto& a : s) cmd += " " + a;
        error_ = "'" + cmd + "' failed: " + out;
        return;
      }
    }
    // Wait for carrier on both ends (LOWER_UP, IFF_RUNNING) before anything
    // starts: Fast DDS lists the running interfaces once, when a participant
    // is created, so a process started in the few ms before carrier uses only
    // loopback for good (it then never meets the other namespace;
    // docs/deploy.md "Start after the network is up").
    for (const auto& [ns, dev] : {std::pair{ns_a_, veth_a}, std::pair{ns_b_, veth_b}}) {
      std::string out;
      bool running = false;
      for (int i = 0; i < 100 && !running; ++i) {
        running = run({"-n", ns, "-o", "link", "show", "dev", dev}, &out) && out.find("LOWER_UP") != std::string::npos;
        if (!running) std::this_thread::sleep_for(std::chrono::milliseconds(50));
      }
      if (!running) {
        error_ = "veth " + dev + " in " + ns + " has no carrier after 5 s: " + out;
        return;
      }
    }
    ok_ = true;
  }
  ~NetnsPair() {
    std::string out;
    run({"netns", "del", ns_a_}, &out);
    run({"netns", "del", ns_b_}, &out);
  }
  NetnsPair(const NetnsPair&) = delete;
  NetnsPair& operator=(const NetnsPair&) = delete;

  bool ok() const { return ok_; }
  const std::string& error() const { return error_; }
  /// Runs `ip -n <namespace a or b> args...`; "" when it succeeded, else the
  /// command and its output.
  std::string ip_in_a(const std::vector<std::string>& args) const { return ip_in(ns_a_, args); }
  std::string ip_in_b(const std::vector<std::string>& args) const { return ip_in(ns_b_, args); }
  /// A default route in each namespace through the veth link (a via b, b via
  /// a), as a host on a network has: multicast then has a route
  /// (`ip route get 239.255.0.1`) like on a usual machine. "" or the error.
  std::string add_default_routes() const {
    std::string e = ip_in_a({"route", "add", "default", "via", kAddrB});
    if (e.empty()) e = ip_in_b({"route", "add", "default", "via", kAddrA});
    return e;
  }
  /// argv that runs `command` inside namespace a or b.
  std::vector<std::string> in_a(std::vector<std::string> command) const { return in(ns_a_, std::move(command)); }
  std::vector<std::string> in_b(std::vector<std::string> command) const { return in(ns_b_, std::move(command)); }

 private:
  std::vector<std::string> in(const std::string& ns, std::vector<std::string> command) const {
    std::vector<std::string> argv = {ip_, "netns", "exec", ns};
    argv.insert(argv.end(), command.begin(), command.end());
    return argv;
  }
  std::string ip_in(const std::string& ns, const std::vector<std::string>& args) const {
    std::vector<std::string> full = {"-n", ns};
    full.insert(full.end(), args.begin(), args.end());
    std::string out;
    if (run(full, &out)) return "";
    std::string cmd = "ip";
    for (const auto& a : full) cmd += " " + a;
    return "'" + cmd + "' failed: " + out;
  }
  bool run(const std::vector<std::string>& args, std::string* out) const {
    std::vector<std::string> argv = {ip_};
    argv.insert(argv.end(), args.begin(), args.end());
    const std::string log = (std::filesystem::temp_directory_path() /
                             ("omnislam_netns_" + std::to_string(getpid()) + ".log")).string();
    Child c(argv, {}, log);
    const int code = c.started() ? c.wait(std::chrono::seconds(20)) : -3;
    *out = c.output();
    std::filesystem::remove(log);
    return code == 0;
  }

  std::string ip_, ns_a_, ns_b_, error_;
  bool ok_ = false;
};

}  // namespace omnislam::fixtures
