// PNG / JPEG bytes -> 8-bit grey cv::Mat, the pixels cv::imdecode(bytes,
// cv::IMREAD_GRAYSCALE) gives (tests/image compares both on every PNG colour
// type and bit depth and on grey and colour JPEGs), without OpenCV's
// imgcodecs module and the ~140 shared libraries it loads on Debian
// (common/image/CMakeLists.txt). Not handled, an error instead: CMYK JPEGs.
// Unlike cv::imdecode, an EXIF orientation tag is not applied (the pixels
// as stored, as the calibration describes them).
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include <opencv2/core.hpp>

#include "common/core/result.hpp"

namespace omnislam::image {

/// `encoding` is "png" or "jpeg". The size the header claims is checked
/// against limits::kMaxImageSide before anything is allocated. Errors say
/// what is wrong; the caller names the source.
Result<cv::Mat> decode_gray(std::span<const std::uint8_t> bytes, std::string_view encoding);

/// A PNG or JPEG file (told by its first bytes) as 8-bit grey; errors name `path`.
Result<cv::Mat> read_gray_file(const std::string& path);

}  // namespace omnislam::image
