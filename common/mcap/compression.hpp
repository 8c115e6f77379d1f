// Chunk compression (internal to common/mcap): zstd frames and LZ4 frames.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "common/core/result.hpp"
#include "common/mcap/records.hpp"

namespace omnislam::mcap {

/// Into `out` (resized; its capacity is reused across calls). level 0 = the
/// codec's default. Not for Compression::None (nothing to do).
Status compress(Compression c, std::span<const std::uint8_t> in, int level,
                std::vector<std::uint8_t>& out);
/// Into `out`; fails unless exactly `uncompressed_size` bytes come out.
Status decompress(Compression c, std::span<const std::uint8_t> in, std::uint64_t uncompressed_size,
                  std::vector<std::uint8_t>& out);

}  // namespace omnislam::mcap
