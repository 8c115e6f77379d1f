#include "common/dataset/dataset.hpp"

#include <filesystem>

#include "common/core/limits.hpp"
#include "common/core/log.hpp"

namespace omnislam::dataset {

TimeNs event_stamp(const Event& e) {
  if (const auto* i = std::get_if<ImageEvent>(&e)) return i->stamp_ns;
  if (const auto* s = std::get_if<ScanEvent>(&e)) return s->stamp_ns;
  return 0;
}

void DatasetReader::warn(const std::string& message) {
  warnings_.push_back(message);
  if (options_.on_warning) {
    options_.on_warning(message);
  } else {
    log().warn("{}", message);
  }
}

std::optional<std::pair<std::uint32_t, std::uint32_t>> png_size(std::span<const std::uint8_t> b) {
  static const std::uint8_t sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  if (b.size() < 24 || !std::equal(sig, sig + 8, b.begin())) return std::nullopt;
  if (b[12] != 'I' || b[13] != 'H' || b[14] != 'D' || b[15] != 'R') return std::nullopt;
  auto be32 = [&](std::size_t at) {
    return std::uint32_t(b[at]) << 24 | std::uint32_t(b[at + 1]) << 16 |
           std::uint32_t(b[at + 2]) << 8 | std::uint32_t(b[at + 3]);
  };
  return std::make_pair(be32(16), be32(20));
}

std::optional<std::pair<std::uint32_t, std::uint32_t>> jpeg_size(std::span<const std::uint8_t> b) {
  if (b.size() < 4 || b[0] != 0xFF || b[1] != 0xD8) return std::nullopt;
  std::size_t at = 2;
  while (at + 4 <= b.size()) {
    if (b[at] != 0xFF) return std::nullopt;
    const std::uint8_t m = b[at + 1];
    if (m == 0xFF) {  // fill byte
      ++at;
      continue;
    }
    if (m == 0x01 || (m >= 0xD0 && m <= 0xD7)) {  // no length
      at += 2;
      continue;
    }
    if (m == 0xD9 || m == 0xDA) return std::nullopt;  // end of image / start of scan before any frame header
    const std::size_t len = std::size_t(b[at + 2]) << 8 | b[at + 3];
    if (len < 2) return std::nullopt;
    const bool sof = m >= 0xC0 && m <= 0xCF && m != 0xC4 && m != 0xC8 && m != 0xCC;
    if (sof) {
      if (at + 9 > b.size() || len < 7) return std::nullopt;
      const std::uint32_t h = std::uint32_t(b[at + 5]) << 8 | b[at + 6];
      const std::uint32_t w = std::uint32_t(b[at + 7]) << 8 | b[at + 8];
      return std::make_pair(w, h);
    }
    at += 2 + len;
  }
  return std::nullopt;
}

bool identify_compressed(std::span<const std::uint8_t> bytes, ImageEvent* e) {
  if (auto size = png_size(bytes)) {
    e->encoding = "png";
    e->width = size->first;
    e->height = size->second;
    return true;
  }
  if (bytes.size() >= 3 && bytes[0] == 0xFF && bytes[1] == 0xD8) {
    e->encoding = "jpeg";
    return true;
  }
  return false;
}

Status check_image_header(std::span<const std::uint8_t> bytes, const std::string& encoding) {
  std::optional<std::pair<std::uint32_t, std::uint32_t>> size;
  if (encoding == "png") {
    size = png_size(bytes);
    if (!size) return fail("not a PNG file (no PNG signature and IHDR header in its " +
                           std::to_string(bytes.size()) + " bytes)");
  } else if (encoding == "jpeg") {
    size = jpeg_size(bytes);
    if (!size) return fail("not a JPEG file (no frame header in its " + std::to_string(bytes.size()) + " bytes)");
  } else {
    return fail("'" + encoding + "' is not a compressed image encoding (png, jpeg)");
  }
  const auto [w, h] = *size;
  if (w == 0 || h == 0 || w > limits::kMaxImageSide || h > limits::kMaxImageSide) {
    return fail(std::string(encoding == "png" ? "PNG" : "JPEG") + " header claims " + std::to_string(w) + "x" +
                std::to_string(h) + " px: each side must be 1.." + std::to_string(limits::kMaxImageSide) +
                " (damaged or not a camera image); not decoded");
  }
  return {};
}

Result<std::unique_ptr<DatasetReader>> open_dataset(const std::string& path, DatasetOptions options) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::exists(path, ec)) return fail(path + ": does not exist");
  if (fs::is_regular_file(path, ec)) return open_mcap(path, std::move(options));
  if (fs::is_directory(path, ec)) {  // an unreadable folder is said so, not "not a dataset"
    fs::directory_iterator probe(path, ec);
    if (ec) return fail(path + ": cannot read the folder: " + ec.message());
  }
  if (fs::is_directory(fs::path(path) / "mav0", ec)) return open_euroc(path, std::move(options));
  if (fs::is_directory(fs::path(path) / "velodyne_points", ec) ||
      fs::is_directory(fs::path(path) / "image_00", ec)) {
    return open_kitti(path, std::move(options));
  }
  return fail(path + ": not a dataset this reader knows (no mav0/ for EuRoC, no image_00/ or "
                     "velodyne_points/ for KITTI raw, and not an MCAP file)");
}

}  // namespace omnislam::dataset
