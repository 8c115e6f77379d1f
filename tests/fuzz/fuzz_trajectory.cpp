// libFuzzer target: the trajectory readers (common/eval/trajectory_io.cpp):
// TUM, EuRoC CSV, KITTI poses alone and with a times file, and the format
// detection, through in-memory files. First input byte: bits 0-1 the reader
// (tum, euroc, kitti, kitti + times), bit 2 allow_duplicate_stamps; for
// kitti + times the rest is split at its first NUL byte: poses, then times.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

#include "common/eval/trajectory_io.hpp"
#include "tests/fuzz/fuzz_support.hpp"

using namespace omnislam;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bool quiet = (fuzz::quiet(), true);
  (void)quiet;
  static fuzz::MemFile poses_file, times_file;
  if (size < 1) return 0;
  const std::uint8_t sel = data[0];
  std::span<const std::uint8_t> rest(data + 1, size - 1);
  eval::ReadOptions options;
  options.allow_duplicate_stamps = (sel & 4) != 0;
  switch (sel & 3) {
    case 0: (void)eval::read_tum(poses_file.write(rest), options); break;
    case 1: (void)eval::read_euroc(poses_file.write(rest), options); break;
    case 2: (void)eval::read_kitti(poses_file.write(rest), std::nullopt, options); break;
    case 3: {
      const auto nul = std::find(rest.begin(), rest.end(), std::uint8_t{0});
      const std::size_t k = static_cast<std::size_t>(nul - rest.begin());
      const std::string& poses = poses_file.write(rest.first(k));
      const std::string& times = times_file.write(rest.subspan(std::min(k + 1, rest.size())));
      (void)eval::read_kitti(poses, times, options);
      break;
    }
  }
  // What omnislam-evaluate does without --ref-format: detect, then read.
  if (auto format = eval::detect_format(poses_file.path()); format && *format != eval::TrajectoryFormat::mcap)
    (void)eval::read_trajectory(poses_file.path(), *format, std::nullopt, options);
  return 0;
}
