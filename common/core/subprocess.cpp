#include "common/core/subprocess.hpp"

#include <regex>

namespace omnislam {

std::optional<std::string> wait_for_output(const Child& child, const std::string& pattern,
                                           std::chrono::milliseconds timeout) {
  const std::regex re(pattern);
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (true) {
    const std::string out = child.output();
    std::smatch m;
    if (std::regex_search(out, m, re)) return m.size() > 1 ? m[1].str() : m[0].str();
    if (std::chrono::steady_clock::now() >= end) return std::nullopt;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
}

}  // namespace omnislam
