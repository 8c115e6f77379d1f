// omnislam-convert: EuRoC/KITTI folder (or MCAP) -> MCAP, and MCAP (or a
// folder) -> EuRoC folder. PNG/JPEG bytes pass through unchanged, so folder
// -> MCAP -> folder gives the same image and scan files.
// --foxglove: a recording -> the same recording plus the live view's
// Foxglove channels (foxglove.hpp).
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>

#include <unistd.h>


#include "common/core/cli.hpp"
#include "common/core/limits.hpp"
#include "common/core/log.hpp"
#include "common/dataset/convert.hpp"
#include "common/mcap/reader.hpp"
#include "services/sensor_replayer/image_wire.hpp"
#include "tools/convert/foxglove.hpp"

using namespace omnislam;

namespace {

// Raw pixels -> PNG with the replayer's encoder (one place that checks the
// sizes against the bytes before OpenCV wraps them).
Result<std::vector<std::uint8_t>> encode_png(const dataset::ImageEvent& im) {
  if (im.encoding != "mono8" && im.encoding != "mono16" && im.encoding != "rgb8" && im.encoding != "bgr8")
    return fail("cannot write a " + im.encoding + " image as PNG");
  dataset::ImageEvent copy = im;
  if (auto s = replay::encode_for_wire(copy, "png"); !s) return s.error();
  return std::move(copy.data);
}

// Files of a folder that are not sensor data (ground truth, sensor.yaml,
// rig files, the simulator's notes) travel as MCAP attachments named by their
// path relative to the folder, so folder -> MCAP -> folder gives them back.
bool is_sensor_data(const std::filesystem::path& rel) {
  const auto parts = std::vector<std::filesystem::path>(rel.begin(), rel.end());
  if (parts.size() < 3 || parts[0] != "mav0") return false;
  const std::string sensor = parts[1].string();
  if (sensor.rfind("cam", 0) != 0 && sensor != "lidar0") return false;
  return (parts.size() == 3 && parts[2] == "data.csv") || (parts.size() == 4 && parts[2] == "data");
}

Result<std::size_t> attach_folder_files(const std::filesystem::path& root,
                                        const std::vector<std::filesystem::path>& outputs, mcap::Writer& w) {
  std::size_t n = 0;
  std::error_code ec;
  for (const auto& e : std::filesystem::recursive_directory_iterator(root)) {
    if (!e.is_regular_file()) continue;
    const auto rel = std::filesystem::relative(e.path(), root);
    if (is_sensor_data(rel)) continue;
    // The output itself when it is written into the input folder (measured: a
    // 1.7 GB MCAP carried an 881 MB attachment of its own first half, which
    // every reader then loaded at open). Both the file being written and the
    // output it will replace.
    if (std::any_of(outputs.begin(), outputs.end(),
                    [&](const std::filesystem::path& o) { return std::filesystem::equivalent(e.path(), o, ec); }))
      continue;
    std::ifstream in(e.path(), std::ios::binary);
    mcap::Attachment a;
    a.name = rel.generic_string();
    const auto ext = rel.extension().string();
    a.media_type = ext == ".csv" ? "text/csv" : ext == ".yaml" ? "application/yaml" : "application/octet-stream";
    a.data.assign(std::istreambuf_iterator<char>(in), {});
    if (auto s = w.write_attachment(a); !s) return s.error();
    ++n;
  }
  return n;
}

Result<std::size_t> restore_folder_files(const std::string& mcap_path, const std::filesystem::path& root) {
  mcap::ReaderOptions o;
  o.on_warning = [](const std::string&) {};  // the dataset reader already reported them
  auto r = mcap::Reader::open(mcap_path, o);
  if (!r) return r.error();
  std::size_t n = 0;
  for (const auto& a : (*r)->attachments()) {
    const std::filesystem::path rel(a.name);
    bool safe = !a.name.empty() && rel.is_relative();
    for (const auto& part : rel) safe = safe && part != "..";
    if (!safe) {
      std::fprintf(stderr, "warning: %s: attachment '%s' is not a relative path inside the folder; not written\n",
                   mcap_path.c_str(), a.name.c_str());
      continue;
    }
    std::filesystem::create_directories((root / rel).parent_path());
    std::ofstream(root / rel, std::ios::binary)
        .write(reinterpret_cast<const char*>(a.data.data()), static_cast<std::streamsize>(a.data.size()));
    ++n;
  }
  return n;
}

}  // namespace

/// `write` writes (and closes) the MCAP it is given the name of: a temporary
/// file beside `output`, renamed over it only when `write` succeeded, so a
/// failed convert leaves an existing output as it was.
Status write_mcap_atomically(const std::string& output, const std::function<Status(const std::string& partial)>& write) {
  namespace fs = std::filesystem;
  const std::string partial = output + ".partial-" + std::to_string(::getpid());
  Status st = write(partial);
  std::error_code ec;
  if (st) {
    fs::rename(partial, output, ec);
    if (ec) st = fail(output + ": cannot rename " + partial + " to it: " + ec.message());
  }
  if (!st) {
    fs::remove(partial, ec);
    if (fs::exists(output, ec)) std::fprintf(stderr, "note: %s is unchanged\n", output.c_str());
  }
  return st;
}

int foxglove_mode(const std::string& input, const std::string& output, const mcap::WriterOptions& wo,
                  const tools::FoxgloveOptions& fo) {
  if (!std::filesystem::is_regular_file(input)) {
    std::fprintf(stderr, "error: --foxglove: input %s is not an MCAP file (a recording of omnislam-record)\n",
                 input.c_str());
    return 2;
  }
  if (output.size() <= 5 || output.substr(output.size() - 5) != ".mcap") {
    std::fprintf(stderr, "error: --foxglove: output %s must be an MCAP file (name ending in .mcap)\n", output.c_str());
    return 2;
  }
  std::size_t warnings = 0;
  auto warn = [&](const std::string& m) {
    if (++warnings <= 20) std::fprintf(stderr, "warning: %s\n", m.c_str());
    else if (warnings == 21) std::fprintf(stderr, "warning: more warnings follow; only their count is printed\n");
  };
  auto progress = [](std::uint64_t n) {
    std::fprintf(stderr, "%llu messages read\r", static_cast<unsigned long long>(n));
  };
  tools::FoxgloveStats stats;
  const Status st = write_mcap_atomically(output, [&](const std::string& partial) -> Status {
    auto w = mcap::Writer::open(partial, wo);
    if (!w) return w.error();
    auto s = tools::add_foxglove_channels(input, **w, fo, warn, isatty(2) ? progress : std::function<void(std::uint64_t)>{});
    if (!s) return s.error();
    stats = *s;
    return (*w)->close();
  });
  if (!st) {
    std::fprintf(stderr, "error: %s\n", st.message().c_str());
    return 1;
  }
  std::uint64_t converted = 0;
  std::string per_topic;
  for (const auto& [topic, n] : stats.converted) {
    converted += n;
    per_topic += "  " + topic + ": " + std::to_string(n) + "\n";
  }
  std::printf("%s -> %s: %llu messages copied, %llu converted for Foxglove, %llu did not decode, %llu bad images, "
              "%zu warning(s)\n%s",
              input.c_str(), output.c_str(), static_cast<unsigned long long>(stats.messages_in),
              static_cast<unsigned long long>(converted), static_cast<unsigned long long>(stats.decode_errors),
              static_cast<unsigned long long>(stats.bad_images), warnings, per_topic.c_str());
  return 0;
}

int main(int argc, char** argv) {
  std::string input, output, compression = "zstd", image_encoding = "keep";
  double chunk_mb = 4.0;
  bool foxglove = false;
  tools::FoxgloveOptions fo;
  CLI::App app{"omnislam-convert: EuRoC/KITTI folder <-> MCAP; a recording -> a recording with Foxglove channels"};
  app.add_option("input", input, "EuRoC/ASL folder, KITTI raw drive folder or MCAP file")->required();
  app.add_option("output", output, "output: a name ending in .mcap writes MCAP, anything else an EuRoC folder")->required();
  app.add_option("--compression", compression, "MCAP chunk compression: zstd | lz4 | none")
      ->check(CLI::IsMember({"zstd", "lz4", "none"}))->capture_default_str();
  app.add_option("--chunk-size", chunk_mb, "MB of uncompressed data per MCAP chunk")
      ->check(cli::range(0.001, static_cast<double>(limits::kMaxMcapChunkBytes >> 20)))->capture_default_str();
  app.add_option("--image-encoding", image_encoding,
                 "to MCAP: keep (PNG/JPEG bytes as they are) | raw (decoded to mono8/rgb8/mono16 pixels, as a "
                 "camera driver delivers them: replay then costs no decode)")
      ->check(CLI::IsMember({"keep", "raw"}))->capture_default_str();
  auto* fox = app.add_flag("--foxglove", foxglove,
                           "input is a recording (omnislam-record's MCAP): write it unchanged plus the live view's "
                           "Foxglove channels (live/pose, live/tf, live/tf/cameras, live/trajectory, live/map, "
                           "live/health, live/cam/<i>/features, live/cam/<i>/image from recorded images; "
                           "docs/live-view.md)");
  app.add_option("--thumbnail-width", fo.live.thumbnail_width, "--foxglove: thumbnails at most this wide [px] (0 = full size)")
      ->needs(fox)->capture_default_str();
  app.add_option("--thumbnail-hz", fo.thumbnail_hz, "--foxglove: thumbnails per camera and second of log time (0 = none)")
      ->needs(fox)->check(cli::at_least(0))->capture_default_str();
  app.add_option("--aggregate-hz", fo.aggregate_hz,
                 "--foxglove: live/trajectory and live/map per second of log time (and once at the end)")
      ->needs(fox)->check(cli::at_least(0))->capture_default_str();
  app.add_option("--ground-truth", fo.ground_truth,
                 "--foxglove: reference trajectory (TUM or EuRoC CSV) written as live/ground_truth, start-aligned "
                 "at the first metric pose")
      ->needs(fox);
  if (auto rc = cli::parse(app, argc, argv)) return *rc;
  init_logging("convert", "info");
  namespace fs = std::filesystem;
  // The output must not be the input (measured: `convert x.mcap x.mcap` left
  // 23 KB of an 18 MB recording, exit 0): the same file by any name, a
  // symlink or a hard link included.
  {
    std::error_code ec;
    if (fs::exists(output, ec) && fs::equivalent(input, output, ec)) {
      std::fprintf(stderr, "error: output %s is the input %s (the same file); nothing written\n", output.c_str(),
                   input.c_str());
      return 2;
    }
  }

  mcap::WriterOptions wo;
  wo.compression = *mcap::parse_compression(compression);
  wo.chunk_size = static_cast<std::uint64_t>(chunk_mb * 1024 * 1024);
  wo.chunk_duration_ns = 0;
  if (foxglove) return foxglove_mode(input, output, wo, fo);

  auto in = dataset::open_dataset(input);
  if (!in) {
    std::fprintf(stderr, "error: %s\n", in.message().c_str());
    return 2;
  }
  Result<dataset::ConvertStats> st = fail("not run");
  if (output.size() > 5 && output.substr(output.size() - 5) == ".mcap") {
    dataset::ConvertStats result;
    bool not_opened = false;
    const Status s = write_mcap_atomically(output, [&](const std::string& partial) -> Status {
      auto w = dataset::ContractMcapWriter::open(partial, wo);
      not_opened = !w;
      if (!w) return w.error();
      std::function<Status(dataset::ImageEvent&)> prepare;
      if (image_encoding == "raw") prepare = [](dataset::ImageEvent& im) { return replay::encode_for_wire(im, "raw"); };
      auto conv = dataset::dataset_to_mcap(**in, **w, prepare);
      if (!conv) return conv.error();
      if (std::filesystem::is_directory(input)) {
        auto n = attach_folder_files(input, {output, partial}, (*w)->raw());
        if (!n) return n.error();
        std::printf("%zu other file(s) of the folder attached\n", *n);
      }
      if (auto s = (*w)->close(); !s) return s;
      result = *conv;
      return ok_status();
    });
    if (not_opened) {
      std::fprintf(stderr, "error: %s\n", s.message().c_str());
      return 2;
    }
    st = s ? Result<dataset::ConvertStats>(result) : Result<dataset::ConvertStats>(s.error());
  } else {
    auto w = dataset::EurocWriter::create(output);
    if (!w) {
      std::fprintf(stderr, "error: %s\n", w.message().c_str());
      return 2;
    }
    st = dataset::dataset_to_folder(**in, **w, encode_png);
    if (st && std::filesystem::is_regular_file(input)) {
      auto n = restore_folder_files(input, output);  // after the calibration files: the originals win
      if (!n) st = n.error();
      else std::printf("%zu attached file(s) written back\n", *n);
    }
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
