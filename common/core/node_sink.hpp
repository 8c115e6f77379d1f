// NodeSink: where a service's message logic (a "node": messages in, messages
// out, no transport) reports counters and warnings. The service wires it to
// its Health reporter; tests and the in-process pipeline record or ignore it.
#pragma once

#include <cstdint>
#include <functional>
#include <string>

namespace omnislam {

struct NodeSink {
  /// Add n to counter `counter` (Health counters: events since start).
  std::function<void(const std::string& counter, std::uint64_t n)> count = [](const std::string&, std::uint64_t) {};
  /// Set value `name` to v (Health counters that are levels: features in the last frame, last latency).
  std::function<void(const std::string& name, std::uint64_t v)> gauge = [](const std::string&, std::uint64_t) {};
  /// A problem with one input, naming the input and the problem (Health's last error).
  std::function<void(const std::string& message)> warn = [](const std::string&) {};
  /// News that is no problem, e.g. a sensor back after an outage that was warned: logged, and
  /// not Health's last error (which keeps saying what went wrong).
  std::function<void(const std::string& message)> info = [](const std::string&) {};
};

}  // namespace omnislam
