// MCAP write and read throughput [MB/s of message payload] with zstd, lz4 and
// no compression, on image-sized messages (1616x1232 rgb8, ~6 MB, the [C]
// preset's camera). Pixels: the six real nuScenes camera images of
// ../shared/data/nuscenes_frame resized to 1616x1232 (read in place), so the
// compression ratio is that of real images; synthetic noise if absent.
//   bench_mcap [frames=30] [dir=/tmp]
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <cstdlib>
#include <random>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/mcap/reader.hpp"
#include "common/mcap/writer.hpp"
#include "tests/support/test_data.hpp"

using namespace omnislam;
namespace fs = std::filesystem;

int main(int argc, char** argv) {
  const int frames = argc > 1 ? std::atoi(argv[1]) : 30;
  const fs::path dir = argc > 2 ? argv[2] : "/tmp";
  std::vector<std::vector<std::uint8_t>> images;
  const fs::path shared = omnislam::test::test_data("nuscenes_frame");
  std::error_code ec;
  if (fs::is_directory(shared, ec)) {
    for (const auto& e : fs::directory_iterator(shared)) {
      if (e.path().extension() != ".jpg") continue;
      cv::Mat m = cv::imread(e.path().string(), cv::IMREAD_COLOR);
      if (m.empty()) continue;
      cv::resize(m, m, cv::Size(1616, 1232));
      images.emplace_back(m.datastart, m.dataend);
    }
  }
  const char* source = "nuScenes camera images";
  if (images.empty()) {
    source = "synthetic noise (shared data not found)";
    std::mt19937 rng(1);
    images.emplace_back(1616 * 1232 * 3);
    for (auto& b : images[0]) b = static_cast<std::uint8_t>(rng());
  }
  std::printf("payload: %d messages of %zu bytes (%s)\n\n", frames, images[0].size(), source);
  std::printf("%-6s %12s %12s %10s %12s %10s\n", "codec", "write MB/s", "read MB/s", "ratio", "file MB", "chunks");
  for (auto c : {mcap::Compression::None, mcap::Compression::Lz4, mcap::Compression::Zstd}) {
    const std::string path = (dir / (std::string("omnislam_bench_") + mcap::to_string(c) + ".mcap")).string();
    mcap::WriterOptions o;
    o.compression = c;
    const auto t0 = std::chrono::steady_clock::now();
    std::uint64_t payload = 0;
    {
      auto w = mcap::Writer::open(path, o);
      if (!w) {
        std::fprintf(stderr, "%s\n", w.message().c_str());
        return 1;
      }
      auto s = (*w)->add_schema("omnislam::msg::Image", "omgidl", std::vector<std::uint8_t>{'x'});
      auto ch = (*w)->add_channel(*s, "omnislam/cam/0/image", "cdr");
      for (int k = 0; k < frames; ++k) {
        const auto& img = images[k % images.size()];
        if (auto st = (*w)->write_message(*ch, k, 1'000'000'000ull + k * 50'000'000ull, 0, img); !st) {
          std::fprintf(stderr, "%s\n", st.message().c_str());
          return 1;
        }
        payload += img.size();
      }
      if (auto st = (*w)->close(); !st) return 1;
    }
    const double write_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const auto t1 = std::chrono::steady_clock::now();
    std::uint64_t read_bytes = 0;
    auto r = mcap::Reader::open(path);
    if (!r) return 1;
    while (true) {
      auto m = (*r)->next();
      if (!m || !*m) break;
      read_bytes += (*m)->data.size();
    }
    const double read_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
    const double file_mb = static_cast<double>(fs::file_size(path)) / 1e6;
    std::printf("%-6s %12.0f %12.0f %10.2f %12.1f %10u\n", mcap::to_string(c), payload / 1e6 / write_s,
                read_bytes / 1e6 / read_s, payload / 1e6 / file_mb, file_mb,
                (*r)->statistics() ? (*r)->statistics()->chunk_count : 0u);
    if (!std::getenv("BENCH_KEEP")) fs::remove(path);
  }
  std::printf("\nMB = 1e6 bytes of message payload; write includes compression and the summary,\n"
              "read includes decompression and chunk CRC checks (page cache warm: the file was just written).\n");
  return 0;
}
