// The per-frame Trace: every stage appends its name and a wall-clock stamp
// when it finishes, so latency from exposure to pose can be split by stage
// across processes (and hosts with synchronised clocks).
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "common/core/time.hpp"
#include "common/msg/messages.hpp"

namespace omnislam::msg {

inline constexpr std::size_t kMaxTraceStages = 16;  // sequence<TraceStage, 16>

/// Appends `stage` stamped `now`; when the trace is full the last entry is
/// replaced (so the newest stage is never lost). Returns false when full.
inline bool add_stage(Trace& trace, const std::string& stage, TimeNs now = now_ns()) {
  TraceStage s;
  s.stage(stage);
  s.stamp_ns(now);
  if (trace.stages().size() >= kMaxTraceStages) {
    trace.stages().back() = s;
    return false;
  }
  trace.stages().push_back(s);
  return true;
}

/// Per-stage latencies [ns]: (stage, stamp - previous stamp), the first
/// measured from the exposure, plus ("total", last stamp - exposure).
inline std::vector<std::pair<std::string, TimeNs>> stage_latencies(const Trace& trace) {
  std::vector<std::pair<std::string, TimeNs>> out;
  TimeNs prev = trace.exposure_ns();
  for (const auto& s : trace.stages()) {
    out.emplace_back(s.stage().to_string(), s.stamp_ns() - prev);
    prev = s.stamp_ns();
  }
  out.emplace_back("total", prev - trace.exposure_ns());
  return out;
}

}  // namespace omnislam::msg
