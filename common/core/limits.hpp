// Upper bounds on sizes that come from input (file headers, YAML values, record
// lengths): every reader checks what the input claims against these before it
// allocates, so a damaged or hostile file gives an error naming the file and
// the value instead of std::length_error / std::bad_alloc / an OpenCV abort.
// One place for all of them; docs/robustness.md lists them.
#pragma once

#include <cstdint>

namespace omnislam::limits {

/// Largest image width or height [px] a camera, a rig file or an image file
/// may have (16384 = 2.7x a 6K sensor side; a 16384 x 16384 mono8 image is 256 MB).
inline constexpr std::int64_t kMaxImageSide = 16384;

/// Largest uncompressed MCAP chunk [bytes] a reader allocates (and the largest
/// chunk size the recorder and the converter accept): 1 GiB.
inline constexpr std::uint64_t kMaxMcapChunkBytes = 1ull << 30;

/// Largest LiDAR scan [points] a reader delivers (a 128-beam sensor at 4096
/// columns is 0.5 M points; 16 M is 32 of those).
inline constexpr std::uint64_t kMaxScanPoints = 16ull << 20;

/// Largest working memory [bytes] libjpeg may use to decode one JPEG
/// (common/image/decode_gray.cpp): a progressive JPEG keeps every DCT
/// coefficient (2 bytes per pixel and component), so a 300-byte file claiming
/// 16384 x 16384 asked for 0.8-1.5 GB and tens of seconds (fuzzing). 512 MB
/// holds a progressive 16384 x 16384 grey or 8K x 8K 4:2:0 colour image;
/// baseline JPEGs need a few MB whatever their size.
inline constexpr long kMaxJpegDecodeBytes = 512L << 20;

}  // namespace omnislam::limits
