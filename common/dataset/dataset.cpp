#include "common/dataset/dataset.hpp"

#include <filesystem>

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

Result<std::unique_ptr<DatasetReader>> open_dataset(const std::string& path, DatasetOptions options) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::exists(path, ec)) return fail(path + ": does not exist");
  if (fs::is_regular_file(path, ec)) return open_mcap(path, std::move(options));
  if (fs::is_directory(fs::path(path) / "mav0", ec)) return open_euroc(path, std::move(options));
  if (fs::is_directory(fs::path(path) / "velodyne_points", ec) ||
      fs::is_directory(fs::path(path) / "image_00", ec)) {
    return open_kitti(path, std::move(options));
  }
  return fail(path + ": not a dataset this reader knows (no mav0/ for EuRoC, no image_00/ or "
                     "velodyne_points/ for KITTI raw, and not an MCAP file)");
}

}  // namespace omnislam::dataset
