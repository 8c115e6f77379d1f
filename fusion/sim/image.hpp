// Plain image buffers of the simulator (no OpenCV in the public headers).
#pragma once

#include <cstdint>
#include <vector>

namespace omnislam::sim {

/// 8-bit grey image, row-major, pixels[v * width + u].
struct GrayImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> pixels;

  std::uint8_t at(int u, int v) const { return pixels[static_cast<std::size_t>(v) * width + u]; }
};

/// Float image, row-major; the range map holds the distance in metres from
/// the camera centre along the pixel's unit bearing, NaN for sky / outside
/// the valid area.
struct FloatImage {
  int width = 0;
  int height = 0;
  std::vector<float> pixels;

  float at(int u, int v) const { return pixels[static_cast<std::size_t>(v) * width + u]; }
};

}  // namespace omnislam::sim
