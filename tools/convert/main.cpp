// omnislam-convert: EuRoC/KITTI folder (or MCAP) -> MCAP, and MCAP (or a
// folder) -> EuRoC folder. PNG/JPEG bytes pass through unchanged, so folder
// -> MCAP -> folder gives the same image and scan files.
#include <cstdio>
#include <filesystem>

#include <CLI/CLI.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/core/log.hpp"
#include "common/dataset/convert.hpp"

using namespace omnislam;

namespace {

Result<std::vector<std::uint8_t>> encode_png(const dataset::ImageEvent& im) {
  int type = 0;
  if (im.encoding == "mono8") type = CV_8UC1;
  else if (im.encoding == "mono16") type = CV_16UC1;
  else if (im.encoding == "rgb8" || im.encoding == "bgr8") type = CV_8UC3;
  else return fail("cannot write a " + im.encoding + " image as PNG");
  cv::Mat m(static_cast<int>(im.height), static_cast<int>(im.width), type,
            const_cast<std::uint8_t*>(im.data.data()), im.step);
  cv::Mat out = m;
  if (im.encoding == "rgb8") cv::cvtColor(m, out, cv::COLOR_RGB2BGR);
  std::vector<std::uint8_t> png;
  if (!cv::imencode(".png", out, png)) return fail("PNG encoding failed");
  return png;
}

}  // namespace

int main(int argc, char** argv) {
  std::string input, output, compression = "zstd";
  double chunk_mb = 4.0;
  CLI::App app{"omnislam-convert: EuRoC/KITTI folder <-> MCAP"};
  app.add_option("input", input, "EuRoC/ASL folder, KITTI raw drive folder or MCAP file")->required();
  app.add_option("output", output, "output: a name ending in .mcap writes MCAP, anything else an EuRoC folder")->required();
  app.add_option("--compression", compression, "MCAP chunk compression: zstd | lz4 | none")
      ->check(CLI::IsMember({"zstd", "lz4", "none"}))->capture_default_str();
  app.add_option("--chunk-size", chunk_mb, "MB of uncompressed data per MCAP chunk")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  init_logging("convert", "info");

  auto in = dataset::open_dataset(input);
  if (!in) {
    std::fprintf(stderr, "error: %s\n", in.message().c_str());
    return 2;
  }
  Result<dataset::ConvertStats> st = fail("not run");
  if (output.size() > 5 && output.substr(output.size() - 5) == ".mcap") {
    mcap::WriterOptions o;
    o.compression = *mcap::parse_compression(compression);
    o.chunk_size = static_cast<std::uint64_t>(chunk_mb * 1024 * 1024);
    o.chunk_duration_ns = 0;
    auto w = dataset::ContractMcapWriter::open(output, o);
    if (!w) {
      std::fprintf(stderr, "error: %s\n", w.message().c_str());
      return 2;
    }
    st = dataset::dataset_to_mcap(**in, **w);
    if (auto s = (*w)->close(); st && !s) st = s.error();
  } else {
    auto w = dataset::EurocWriter::create(output);
    if (!w) {
      std::fprintf(stderr, "error: %s\n", w.message().c_str());
      return 2;
    }
    st = dataset::dataset_to_folder(**in, **w, encode_png);
  }
  if (!st) {
    std::fprintf(stderr, "error: %s\n", st.message().c_str());
    return 1;
  }
  std::printf("%s -> %s: %llu calibration(s), %llu images (%llu bytes), %llu scans (%llu points), %zu warning(s)\n",
              (*in)->description().c_str(), output.c_str(), static_cast<unsigned long long>(st->calibrations),
              static_cast<unsigned long long>(st->images), static_cast<unsigned long long>(st->image_bytes),
              static_cast<unsigned long long>(st->scans), static_cast<unsigned long long>(st->scan_points),
              (*in)->warnings().size());
  return 0;
}
