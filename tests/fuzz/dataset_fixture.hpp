// A dataset folder for the dataset fuzz targets (fuzz_euroc_dataset,
// fuzz_kitti_dataset): fixed, valid files, of which the input replaces one
// (its first byte picks which), restored after the run. The seeds of a target
// are its files, each behind its selector byte:
// OMNISLAM_FUZZ_WRITE_SEEDS=<dir> makes the target write them there and exit
// (tools/make-fuzz-corpus).
#pragma once

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "tests/fuzz/fuzz_support.hpp"

namespace omnislam::fuzz {

struct FixtureFile {
  std::string path;      ///< relative to the folder
  std::string content;   ///< the valid file
};

class DatasetFixture {
 public:
  DatasetFixture(const std::string& name, std::vector<FixtureFile> files) : files_(std::move(files)) {
    if (const char* out = std::getenv("OMNISLAM_FUZZ_WRITE_SEEDS")) {
      std::filesystem::create_directories(out);
      for (std::size_t k = 0; k < files_.size(); ++k) {
        std::string seed(1, static_cast<char>(k));
        seed += files_[k].content;
        write_file(std::filesystem::path(out) / ("seed-" + std::to_string(k)), seed);
      }
      std::printf("wrote %zu seeds to %s\n", files_.size(), out);
      std::exit(0);
    }
    root_ = scratch_dir(name) / "drive";
    for (const auto& f : files_) {
      std::filesystem::create_directories((root_ / f.path).parent_path());
      write_file(root_ / f.path, f.content);
    }
  }
  ~DatasetFixture() { std::filesystem::remove_all(root_.parent_path()); }

  std::size_t size() const { return files_.size(); }
  const std::filesystem::path& root() const { return root_; }
  const std::string& path(std::size_t k) const { return files_[k].path; }
  /// Puts `bytes` in file k.
  void replace(std::size_t k, std::span<const std::uint8_t> bytes) { write_file(root_ / files_[k].path, bytes); }
  void remove(std::size_t k) { std::filesystem::remove(root_ / files_[k].path); }
  /// File k back to its valid content.
  void restore(std::size_t k) { write_file(root_ / files_[k].path, files_[k].content); }

 private:
  std::vector<FixtureFile> files_;
  std::filesystem::path root_;
};

/// A PNG signature and IHDR claiming w x h 8-bit grey (the dataset readers
/// read the header only; the decoders are fuzzed on their own).
inline std::string png_header(std::uint32_t w, std::uint32_t h) {
  std::string s("\x89PNG\r\n\x1a\n", 8);
  s += std::string("\0\0\0\x0dIHDR", 8);
  for (std::uint32_t v : {w, h})
    for (int b = 3; b >= 0; --b) s += static_cast<char>((v >> (8 * b)) & 0xff);
  s += std::string("\x08\x00\x00\x00\x00", 5);
  s += std::string("\0\0\0\0", 4);  // CRC (not checked by a header reader)
  return s;
}

/// `n` points of `floats` float32 each, values 0.5 k.
inline std::string scan_bytes(int n, int floats) {
  std::string s;
  for (int k = 0; k < n * floats; ++k) {
    const float v = 0.5f * static_cast<float>(k % 17) - 2.0f * static_cast<float>(k % floats == floats - 1);
    s.append(reinterpret_cast<const char*>(&v), sizeof v);
  }
  return s;
}

}  // namespace omnislam::fuzz
