// Chunk compression (internal to common/mcap): zstd frames and LZ4 frames.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "common/core/result.hpp"
#include "common/mcap/records.hpp"

namespace omnislam::mcap {

/// level 0 = the codec's default.
Result<std::vector<std::uint8_t>> compress(Compression c, std::span<const std::uint8_t> in,
                                           int level);
/// Fails unless exactly `uncompressed_size` bytes come out.
Result<std::vector<std::uint8_t>> decompress(Compression c, std::span<const std::uint8_t> in,
                                             std::uint64_t uncompressed_size);

}  // namespace omnislam::mcap
