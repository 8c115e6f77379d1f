#include "services/live_bridge/thumbnail.hpp"

#include <cstdio>
#include <cstdlib>

#include <jpeglib.h>

namespace omnislam::live {

namespace {

/// JPEG of `pixels` (rows of width*channels bytes); channels 1 or 3 (RGB).
std::vector<std::uint8_t> encode_jpeg(const std::vector<std::uint8_t>& pixels, std::uint32_t width,
                                      std::uint32_t height, int channels, int quality) {
  jpeg_compress_struct cinfo;
  jpeg_error_mgr jerr;
  cinfo.err = jpeg_std_error(&jerr);
  jpeg_create_compress(&cinfo);
  unsigned char* out = nullptr;
  unsigned long out_size = 0;
  jpeg_mem_dest(&cinfo, &out, &out_size);
  cinfo.image_width = width;
  cinfo.image_height = height;
  cinfo.input_components = channels;
  cinfo.in_color_space = channels == 1 ? JCS_GRAYSCALE : JCS_RGB;
  jpeg_set_defaults(&cinfo);
  jpeg_set_quality(&cinfo, quality, TRUE);
  jpeg_start_compress(&cinfo, TRUE);
  const std::size_t row_bytes = static_cast<std::size_t>(width) * channels;
  while (cinfo.next_scanline < cinfo.image_height) {
    JSAMPROW row = const_cast<JSAMPROW>(pixels.data() + cinfo.next_scanline * row_bytes);
    jpeg_write_scanlines(&cinfo, &row, 1);
  }
  jpeg_finish_compress(&cinfo);
  jpeg_destroy_compress(&cinfo);
  std::vector<std::uint8_t> bytes(out, out + out_size);
  std::free(out);
  return bytes;
}

}  // namespace

Result<Thumbnail> make_thumbnail(const msg::Image& image, std::uint32_t max_width) {
  const std::string enc = image.encoding().to_string();
  Thumbnail t;
  if (enc == "jpeg" || enc == "png") {
    t.data = image.data();
    t.format = enc;
    t.width = image.width();
    t.height = image.height();
    return t;
  }
  int in_channels = 0, bytes_per_channel = 1;
  if (enc == "mono8") in_channels = 1;
  else if (enc == "rgb8" || enc == "bgr8") in_channels = 3;
  else if (enc == "mono16") in_channels = 1, bytes_per_channel = 2;
  else return fail("image encoding '" + enc + "' has no thumbnail (mono8, rgb8, bgr8, mono16, jpeg, png)");
  const std::uint32_t w = image.width(), h = image.height();
  if (w == 0 || h == 0) return fail("image of " + std::to_string(w) + "x" + std::to_string(h) + " px has no pixels");
  const std::size_t min_step = static_cast<std::size_t>(w) * in_channels * bytes_per_channel;
  if (image.step() < min_step)
    return fail("image step " + std::to_string(image.step()) + " is below width*bytes per pixel " +
                std::to_string(min_step));
  if (image.data().size() < static_cast<std::size_t>(image.step()) * h)
    return fail("image data has " + std::to_string(image.data().size()) + " bytes, step*height is " +
                std::to_string(static_cast<std::size_t>(image.step()) * h));
  // Integer box factor: the smallest that brings the width to max_width or below.
  const std::uint32_t f = max_width == 0 || w <= max_width ? 1 : (w + max_width - 1) / max_width;
  t.width = w / f;
  t.height = h / f;
  if (t.width == 0 || t.height == 0) t.width = std::max(1u, t.width), t.height = std::max(1u, t.height);
  t.scale = 1.0 / f;
  const int out_channels = in_channels;
  std::vector<std::uint8_t> px(static_cast<std::size_t>(t.width) * t.height * out_channels);
  const std::uint8_t* data = image.data().data();
  const bool bgr = enc == "bgr8";
  for (std::uint32_t y = 0; y < t.height; ++y) {
    for (std::uint32_t x = 0; x < t.width; ++x) {
      for (int c = 0; c < out_channels; ++c) {
        const int src_c = bgr ? 2 - c : c;
        std::uint32_t sum = 0;
        for (std::uint32_t dy = 0; dy < f; ++dy) {
          const std::uint8_t* row = data + static_cast<std::size_t>(y * f + dy) * image.step();
          for (std::uint32_t dx = 0; dx < f; ++dx) {
            const std::size_t i = (static_cast<std::size_t>(x * f + dx) * in_channels + src_c) * bytes_per_channel;
            // mono16: little-endian (CDR of the host); the upper byte.
            sum += bytes_per_channel == 2 ? row[i + 1] : row[i];
          }
        }
        px[(static_cast<std::size_t>(y) * t.width + x) * out_channels + c] = static_cast<std::uint8_t>(sum / (f * f));
      }
    }
  }
  t.data = encode_jpeg(px, t.width, t.height, out_channels, 80);
  t.format = "jpeg";
  return t;
}

}  // namespace omnislam::live
