// CRC-32 (IEEE 802.3, reflected, polynomial 0xEDB88320): the checksum MCAP
// uses for chunks, the data section and the summary (same as zlib's crc32).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

namespace omnislam::mcap {

/// Continues a CRC: crc32_update(crc32_update(0, a), b) == CRC of a then b.
/// Start with 0.
std::uint32_t crc32_update(std::uint32_t crc, std::span<const std::uint8_t> bytes);

inline std::uint32_t crc32(std::span<const std::uint8_t> bytes) { return crc32_update(0, bytes); }

}  // namespace omnislam::mcap
