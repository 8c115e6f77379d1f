#include "common/image/decode_gray.hpp"

#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <vector>

#include <fmt/format.h>
#include <jpeglib.h>
#include <jerror.h>
#include <png.h>

#include "common/core/limits.hpp"

namespace omnislam::image {
namespace {

Status check_size(const char* format, std::uint64_t w, std::uint64_t h) {
  if (w == 0 || h == 0 || w > static_cast<std::uint64_t>(limits::kMaxImageSide) ||
      h > static_cast<std::uint64_t>(limits::kMaxImageSide))
    return fail(fmt::format("{} header claims {}x{} px (each side must be 1..{})", format, w, h,
                            limits::kMaxImageSide));
  return {};
}

// ---- PNG: the transformations of OpenCV 4.6 PngDecoder::readData for a
// one-channel 8-bit destination, in its order.
struct PngSource {
  std::span<const std::uint8_t> bytes;
  std::size_t pos = 0;
};

struct PngError {
  char message[200] = "";
};

void png_read_bytes(png_structp png, png_bytep out, png_size_t n) {
  auto* src = static_cast<PngSource*>(png_get_io_ptr(png));
  if (src->bytes.size() - src->pos < n) png_error(png, "the data ends inside the image");
  std::memcpy(out, src->bytes.data() + src->pos, n);
  src->pos += n;
}
void png_on_error(png_structp png, png_const_charp msg) {
  auto* e = static_cast<PngError*>(png_get_error_ptr(png));
  std::snprintf(e->message, sizeof e->message, "%s", msg);
  png_longjmp(png, 1);
}
void png_on_warning(png_structp, png_const_charp) {}

// The libpng calls, under setjmp (libpng's error handler longjmps back
// here). Strictly (C 7.13.2.1, [csetjmp.syn]), locals of the function that
// calls setjmp that are changed before the longjmp are indeterminate after
// it, and no object with a destructor may live between the two: so this
// function only has trivial locals, none read after a jump, and what it
// fills lives in the caller (no setjmp there), reached through pointers.
// False: libpng failed (its message is in the error struct).
bool png_decode_jumping(png_structp png, png_infop info, cv::Mat* gray, std::vector<png_bytep>* rows, Status* status) {
  if (setjmp(png_jmpbuf(png)) != 0) return false;
  png_read_info(png, info);
  png_uint_32 w = 0, h = 0;
  int bit_depth = 0, color_type = 0;
  png_get_IHDR(png, info, &w, &h, &bit_depth, &color_type, nullptr, nullptr, nullptr);
  *status = check_size("PNG", w, h);
  if (!*status) return true;
  gray->create(static_cast<int>(h), static_cast<int>(w), CV_8UC1);
  if (bit_depth == 16) png_set_strip_16(png);
  png_set_strip_alpha(png);
  if (color_type == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
  if ((color_type & PNG_COLOR_MASK_COLOR) == 0 && bit_depth < 8) png_set_expand_gray_1_2_4_to_8(png);
  png_set_rgb_to_gray(png, 1, 0.299, 0.587);
  png_set_interlace_handling(png);
  png_read_update_info(png, info);
  if (png_get_rowbytes(png, info) != static_cast<png_size_t>(w)) png_error(png, "unexpected row size after conversion");
  rows->resize(h);
  for (png_uint_32 y = 0; y < h; ++y) (*rows)[y] = gray->ptr<std::uint8_t>(static_cast<int>(y));
  png_read_image(png, rows->data());
  png_read_end(png, nullptr);
  return true;
}

Result<cv::Mat> decode_png(std::span<const std::uint8_t> bytes) {
  if (bytes.size() < 8 || png_sig_cmp(bytes.data(), 0, 8) != 0) return fail("PNG: no PNG signature");
  PngError err;
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &err, png_on_error, png_on_warning);
  if (!png) return fail("PNG: out of memory");
  png_infop info = png_create_info_struct(png);
  if (!info) {
    png_destroy_read_struct(&png, nullptr, nullptr);
    return fail("PNG: out of memory");
  }
  PngSource src{bytes, 0};
  png_set_read_fn(png, &src, png_read_bytes);
  // Filled by png_decode_jumping, which holds the setjmp (see there).
  cv::Mat gray;
  std::vector<png_bytep> rows;
  Status status;
  if (!png_decode_jumping(png, info, &gray, &rows, &status))
    status = fail(fmt::format("PNG data does not decode: {}", err.message));
  png_destroy_read_struct(&png, &info, nullptr);
  if (!status) return status.error();
  return gray;
}

// ---- JPEG: libjpeg with JCS_GRAYSCALE output (as OpenCV 4.6 JpegDecoder
// for a one-channel destination and a source that is not CMYK).
struct JpegError {
  jpeg_error_mgr mgr;
  std::jmp_buf jump;
  char message[JMSG_LENGTH_MAX] = "";
};

void jpeg_on_error(j_common_ptr cinfo) {
  auto* e = reinterpret_cast<JpegError*>(cinfo->err);
  (*cinfo->err->format_message)(cinfo, e->message);
  std::longjmp(e->jump, 1);
}
// Warnings (level -1: corrupt data libjpeg works around) are ignored, but
// two: the data ending before the image (the file, JWRN_JPEG_EOF, or its
// entropy-coded segment, JWRN_HIT_MARKER). libjpeg then makes up the rest
// (grey rows): a truncated image is an error, as for PNG, not a frame that
// is partly invented. (A few hundred bytes claiming 16384 x 16384 px also
// cost tens of seconds of decoding nothing: fuzzing.)
void jpeg_on_message(j_common_ptr cinfo, int level) {
  const int code = cinfo->err->msg_code;
  if (level < 0 && (code == JWRN_JPEG_EOF || code == JWRN_HIT_MARKER)) jpeg_on_error(cinfo);
}

// The libjpeg calls under setjmp (jpeg_on_error longjmps back here); the
// same rules as png_decode_jumping. False: libjpeg failed (err->message).
bool jpeg_decode_jumping(jpeg_decompress_struct* cinfo, JpegError* err, std::span<const std::uint8_t> bytes,
                         cv::Mat* gray, Status* status) {
  if (setjmp(err->jump) != 0) return false;
  jpeg_create_decompress(cinfo);
  // Beyond this libjpeg would need a backing store, which it has not: an
  // error ("Backing store not supported") instead of the allocation.
  cinfo->mem->max_memory_to_use = limits::kMaxJpegDecodeBytes;
  jpeg_mem_src(cinfo, bytes.data(), static_cast<unsigned long>(bytes.size()));
  jpeg_read_header(cinfo, TRUE);
  *status = check_size("JPEG", cinfo->image_width, cinfo->image_height);
  if (*status && cinfo->num_components == 4) *status = fail("JPEG: CMYK images are not supported");
  if (*status) {
    cinfo->out_color_space = JCS_GRAYSCALE;
    cinfo->out_color_components = 1;
    jpeg_start_decompress(cinfo);
    gray->create(static_cast<int>(cinfo->output_height), static_cast<int>(cinfo->output_width), CV_8UC1);
    while (cinfo->output_scanline < cinfo->output_height) {
      JSAMPROW row = gray->ptr<std::uint8_t>(static_cast<int>(cinfo->output_scanline));
      jpeg_read_scanlines(cinfo, &row, 1);
    }
    jpeg_finish_decompress(cinfo);
  }
  return true;
}

Result<cv::Mat> decode_jpeg(std::span<const std::uint8_t> bytes) {
  if (bytes.size() < 3 || bytes[0] != 0xFF || bytes[1] != 0xD8) return fail("JPEG: no start-of-image marker");
  jpeg_decompress_struct cinfo{};
  JpegError err{};
  cinfo.err = jpeg_std_error(&err.mgr);
  err.mgr.error_exit = jpeg_on_error;
  err.mgr.emit_message = jpeg_on_message;
  // Filled by jpeg_decode_jumping, which holds the setjmp (as for PNG).
  cv::Mat gray;
  Status status;
  if (!jpeg_decode_jumping(&cinfo, &err, bytes, &gray, &status)) {
    status = err.mgr.msg_code == JERR_NO_BACKING_STORE
                 ? fail(fmt::format("JPEG of {}x{} px ({}) needs more than the {} MB a decode may use "
                                    "(limits::kMaxJpegDecodeBytes); not decoded",
                                    cinfo.image_width, cinfo.image_height,
                                    cinfo.progressive_mode ? "progressive" : "baseline", limits::kMaxJpegDecodeBytes >> 20))
                 : fail(fmt::format("JPEG data does not decode: {}", err.message));
  }
  jpeg_destroy_decompress(&cinfo);
  if (!status) return status.error();
  return gray;
}

}  // namespace

Result<cv::Mat> decode_gray(std::span<const std::uint8_t> bytes, std::string_view encoding) {
  if (encoding == "png") return decode_png(bytes);
  if (encoding == "jpeg") return decode_jpeg(bytes);
  return fail(fmt::format("image encoding '{}': expected png or jpeg", encoding));
}

Result<cv::Mat> read_gray_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return fail(fmt::format("{}: cannot open", path));
  const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const bool png = bytes.size() >= 8 && png_sig_cmp(bytes.data(), 0, 8) == 0;
  const bool jpeg = bytes.size() >= 3 && bytes[0] == 0xFF && bytes[1] == 0xD8;
  if (!png && !jpeg) return fail(fmt::format("{}: not a PNG or JPEG file", path));
  auto gray = decode_gray(bytes, png ? "png" : "jpeg");
  if (!gray) return gray.error().context(path);
  return gray;
}

}  // namespace omnislam::image
