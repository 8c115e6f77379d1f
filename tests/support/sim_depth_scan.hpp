// Test support: a simulator LiDAR sweep as the depth registrar's input
// (per-point times in s -> offsets in ns). One copy for the depth and the
// estimation tests.
#pragma once

#include <cmath>
#include <cstdint>

#include "fusion/depth/depth_types.hpp"
#include "fusion/sim/lidar.hpp"

namespace omnislam::test {

inline depth::LidarScan to_depth_scan(const sim::LidarScan& s, std::uint64_t seq) {
  depth::LidarScan out;
  out.stamp_ns = s.stamp_ns;
  out.seq = seq;
  out.p_lidar = s.p_lidar;
  out.ring = s.ring;
  out.time_offset_ns.reserve(s.time_s.size());
  for (float t : s.time_s) out.time_offset_ns.push_back(static_cast<std::int32_t>(std::llround(t * 1e9)));
  return out;
}

}  // namespace omnislam::test
