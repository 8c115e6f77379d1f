// libFuzzer target: the tracker's image decode (services/tracker/image_decode.cpp
// tracker_service::decode_gray on an Image message: validate, the header
// guard dataset::check_image_header, common/image/decode_gray.cpp's libpng /
// libjpeg decode with its setjmp/longjmp error path, the size check) and
// common/image's decode_gray directly. First input byte: bit 0 png / jpeg,
// bit 1 whether the message's width/height are those the header claims (else
// 1x1); the rest is the file bytes.
#include <cstddef>
#include <cstdint>
#include <string>

#include "common/dataset/dataset.hpp"
#include "common/image/decode_gray.hpp"
#include "services/tracker/image_decode.hpp"
#include "tests/fuzz/fuzz_support.hpp"

using namespace omnislam;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bool quiet = (fuzz::quiet(), true);
  (void)quiet;
  if (size < 1) return 0;
  const std::uint8_t sel = data[0];
  std::span<const std::uint8_t> bytes(data + 1, size - 1);
  const std::string enc = (sel & 1) ? "jpeg" : "png";
  (void)image::decode_gray(bytes, enc);

  msg::Image m;
  m.encoding(enc);
  m.width(1);
  m.height(1);
  if (sel & 2) {
    const auto wh = enc == "png" ? dataset::png_size(bytes) : dataset::jpeg_size(bytes);
    if (wh) {
      m.width(wh->first);
      m.height(wh->second);
    }
  }
  m.data(std::vector<std::uint8_t>(bytes.begin(), bytes.end()));
  (void)tracker_service::decode_gray(m, "fuzz/image");
  return 0;
}
