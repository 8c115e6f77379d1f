// Camera thumbnails for the live view: an Image message -> JPEG bytes no
// wider than `max_width` (box-filtered), or the message's own PNG/JPEG bytes
// when it already carries a compressed image.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/core/result.hpp"
#include "common/msg/messages.hpp"

namespace omnislam::live {

struct Thumbnail {
  std::vector<std::uint8_t> data;
  std::string format;  ///< "jpeg" or "png" (foxglove.CompressedImage.format)
  double scale = 1.0;  ///< thumbnail pixels per image pixel
  std::uint32_t width = 0, height = 0;
};

/// Raw encodings mono8, rgb8, bgr8 and mono16 (upper byte) are scaled down
/// and encoded as JPEG (quality 80); "jpeg"/"png" pass through unscaled.
/// Errors name the problem (unknown encoding, data shorter than step*height).
Result<Thumbnail> make_thumbnail(const msg::Image& image, std::uint32_t max_width);

}  // namespace omnislam::live
