// Time on the wire: int64 nanoseconds since the Unix epoch (UTC).
#pragma once

#include <chrono>
#include <cstdint>

namespace omnislam {

using TimeNs = std::int64_t;

inline TimeNs now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}
inline TimeNs steady_now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}
constexpr double ns_to_s(TimeNs t) { return static_cast<double>(t) * 1e-9; }
constexpr TimeNs s_to_ns(double s) { return static_cast<TimeNs>(s * 1e9 + (s >= 0 ? 0.5 : -0.5)); }

}  // namespace omnislam
