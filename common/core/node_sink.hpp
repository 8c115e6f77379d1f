// NodeSink: where a service's message logic (a "node": messages in, messages
// out, no transport) reports counters and warnings. The service wires it to
// its Health reporter; tests and the in-process pipeline record or ignore it.
#pragma once

#include <cstdint>
#include <functional>
#include <string>

namespace omnislam {

struct NodeSink {
  /// Set counter `counter` to n (absolute, monotonic values).
  std::function<void(const std::string& counter, std::uint64_t n)> count = [](const std::string&, std::uint64_t) {};
  /// A problem with one input, naming the input and the problem.
  std::function<void(const std::string& message)> warn = [](const std::string&) {};
};

}  // namespace omnislam
