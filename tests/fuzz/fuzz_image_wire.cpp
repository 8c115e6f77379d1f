// libFuzzer target: the replayer's and the in-process pipeline's image wire
// encoding (services/sensor_replayer/image_wire.cpp encode_for_wire): file
// bytes (png / jpeg) decoded to raw pixels through the header guard and
// cv::imdecode, and raw pixels (mono8, mono16, rgb8, bgr8 with any claimed
// width, height and step) encoded as PNG. First input byte: bits 0-2 the
// case; for raw pixels the next 12 bytes are width, height, step
// (little-endian uint32, width and height taken modulo 4096), the rest the pixels.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

#include "services/sensor_replayer/image_wire.hpp"
#include "tests/fuzz/fuzz_support.hpp"

using namespace omnislam;

namespace {
std::uint32_t u32(const std::uint8_t* p) {
  std::uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bool quiet = (fuzz::quiet(), true);
  (void)quiet;
  if (size < 1) return 0;
  static const char* const kRaw[] = {"mono8", "mono16", "rgb8", "bgr8"};
  const unsigned sel = data[0] & 7;
  dataset::ImageEvent im;
  im.source = "fuzz";
  if (sel < 4) {  // file bytes -> raw pixels
    im.encoding = (sel & 1) ? "jpeg" : "png";
    im.data.assign(data + 1, data + size);
    (void)replay::encode_for_wire(im, "raw");
    return 0;
  }
  if (size < 13) return 0;  // raw pixels -> PNG
  im.encoding = kRaw[sel - 4];
  // A side up to 4095 px keeps the pixels one input can claim (and the
  // encoder's time) small; the bounds themselves are the reader's to check.
  im.width = u32(data + 1) % 4096;
  im.height = u32(data + 5) % 4096;
  im.step = u32(data + 9);
  im.data.assign(data + 13, data + size);
  (void)replay::encode_for_wire(im, "png");
  return 0;
}
