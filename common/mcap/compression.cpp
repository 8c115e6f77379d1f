#include "common/mcap/compression.hpp"

#include "common/core/limits.hpp"

#include <lz4frame.h>
#include <zstd.h>

#include <string>

namespace omnislam::mcap {

Status compress(Compression c, std::span<const std::uint8_t> in, int level,
                std::vector<std::uint8_t>& out) {
  if (c == Compression::None) {
    out.assign(in.begin(), in.end());
    return {};
  }
  if (c == Compression::Zstd) {
    out.resize(ZSTD_compressBound(in.size()));
    const std::size_t n = ZSTD_compress(out.data(), out.size(), in.data(), in.size(),
                                        level == 0 ? 1 : level);
    if (ZSTD_isError(n)) return fail(std::string("zstd compression failed: ") + ZSTD_getErrorName(n));
    out.resize(n);
    return {};
  }
  LZ4F_preferences_t prefs{};
  prefs.compressionLevel = level;
  prefs.frameInfo.contentSize = in.size();
  out.resize(LZ4F_compressFrameBound(in.size(), &prefs));
  const std::size_t n = LZ4F_compressFrame(out.data(), out.size(), in.data(), in.size(), &prefs);
  if (LZ4F_isError(n)) return fail(std::string("lz4 compression failed: ") + LZ4F_getErrorName(n));
  out.resize(n);
  return {};
}

Status decompress(Compression c, std::span<const std::uint8_t> in, std::uint64_t uncompressed_size,
                  std::vector<std::uint8_t>& out) {
  if (c == Compression::None) {
    if (in.size() != uncompressed_size) {
      return fail("uncompressed chunk holds " + std::to_string(in.size()) +
                  " bytes but says uncompressed_size " + std::to_string(uncompressed_size));
    }
    out.assign(in.begin(), in.end());
    return {};
  }
  // A corrupted size field must not make us allocate terabytes: no codec
  // expands more than ~ 1:65000 (zstd's theoretical maximum is below that).
  if (uncompressed_size > limits::kMaxMcapChunkBytes) {
    return fail("uncompressed_size " + std::to_string(uncompressed_size) + " is more than the " +
                std::to_string(limits::kMaxMcapChunkBytes) + " bytes a chunk may hold (limits::kMaxMcapChunkBytes)");
  }
  if (uncompressed_size > 65536ull * (in.size() + 64)) {
    return fail("uncompressed_size " + std::to_string(uncompressed_size) +
                " is impossible for " + std::to_string(in.size()) + " compressed bytes");
  }
  out.resize(uncompressed_size);
  if (c == Compression::Zstd) {
    const std::size_t n = ZSTD_decompress(out.data(), out.size(), in.data(), in.size());
    if (ZSTD_isError(n)) return fail(std::string("zstd: ") + ZSTD_getErrorName(n));
    if (n != uncompressed_size) {
      return fail("zstd: decompressed " + std::to_string(n) + " bytes, uncompressed_size says " +
                  std::to_string(uncompressed_size));
    }
    return {};
  }
  LZ4F_dctx* ctx = nullptr;
  if (LZ4F_isError(LZ4F_createDecompressionContext(&ctx, LZ4F_VERSION))) {
    return fail("lz4: cannot create a decompression context");
  }
  std::size_t produced = 0, consumed = 0;
  std::string error;
  while (consumed < in.size()) {
    std::size_t dst = out.size() - produced, src = in.size() - consumed;
    const std::size_t r = LZ4F_decompress(ctx, out.data() + produced, &dst, in.data() + consumed,
                                          &src, nullptr);
    if (LZ4F_isError(r)) {
      error = std::string("lz4: ") + LZ4F_getErrorName(r);
      break;
    }
    produced += dst;
    consumed += src;
    if (r == 0) break;  // frame complete
    if (dst == 0 && src == 0) {
      error = "lz4: output larger than uncompressed_size " + std::to_string(uncompressed_size);
      break;
    }
  }
  LZ4F_freeDecompressionContext(ctx);
  if (!error.empty()) return fail(error);
  if (produced != uncompressed_size) {
    return fail("lz4: decompressed " + std::to_string(produced) + " bytes, uncompressed_size says " +
                std::to_string(uncompressed_size));
  }
  return {};
}

}  // namespace omnislam::mcap
