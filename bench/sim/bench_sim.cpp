// bench_sim: per preset and scale, the time to build the camera rays, to
// render one rig frame (all cameras), to simulate one LiDAR sweep and to
// write the frame's PNGs. Prints a Markdown table (docs/simulator.md).
//   bench_sim [--threads N] [--frames K] [--presets a,b] [--scales 1,0.25]
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "fusion/sim/dataset_writer.hpp"
#include "fusion/sim/presets.hpp"
#include "fusion/sim/sequence.hpp"

namespace {
double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string x; std::getline(ss, x, ',');) out.push_back(x);
  return out;
}
}  // namespace

int main(int argc, char** argv) {
  using namespace omnislam;
  int threads = 0, frames = 3;
  std::vector<std::string> presets = sim::preset_names();
  std::vector<double> scales = {1.0, 0.25};
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--threads")) threads = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--frames")) frames = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--presets")) presets = split(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--scales")) {
      scales.clear();
      for (const auto& s : split(argv[i + 1])) scales.push_back(std::stod(s));
    }
  }
  const std::string tmp = (std::filesystem::temp_directory_path() / "bench_sim.png").string();
  std::printf("| preset | scale | cameras | pixels/frame | rays setup (s) | render ms/frame | Mpixel/s | LiDAR ms/sweep (points) | PNG ms/frame |\n");
  std::printf("| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n");
  for (const auto& name : presets) {
    for (double scale : scales) {
      auto rig = sim::make_preset(name, scale);
      if (!rig) {
        std::fprintf(stderr, "%s\n", rig.message().c_str());
        return 1;
      }
      sim::SequenceOptions o;
      o.rig = *rig;
      o.duration_s = 10.0;
      o.render.noise_sigma = 2.0;
      o.render.threads = threads;
      auto t0 = std::chrono::steady_clock::now();
      auto seq = sim::Sequence::create(o);
      if (!seq) {
        std::fprintf(stderr, "%s\n", seq.message().c_str());
        return 1;
      }
      const double setup = seconds_since(t0);
      std::int64_t pixels = 0;
      for (const auto& c : o.rig.rig.cameras) pixels += std::int64_t(c.camera.width()) * c.camera.height();
      double render_s = 0.0, png_s = 0.0, lidar_s = 0.0;
      std::size_t points = 0;
      for (int k = 0; k < frames; ++k) {
        t0 = std::chrono::steady_clock::now();
        const sim::Frame f = seq->frame(10 + k * 7);
        render_s += seconds_since(t0);
        t0 = std::chrono::steady_clock::now();
        for (const auto& img : f.images) (void)sim::write_png(img, tmp);
        png_s += seconds_since(t0);
        t0 = std::chrono::steady_clock::now();
        points += seq->scan(10 + k * 7).size();
        lidar_s += seconds_since(t0);
      }
      std::printf("| %s | %g | %zu | %lld | %.2f | %.1f | %.2f | %.1f (%zu) | %.1f |\n", name.c_str(),
                  scale, o.rig.rig.cameras.size(), static_cast<long long>(pixels), setup,
                  1e3 * render_s / frames, pixels * frames / render_s * 1e-6,
                  1e3 * lidar_s / frames, points / frames, 1e3 * png_s / frames);
      std::fflush(stdout);
    }
  }
  std::filesystem::remove(tmp);
  return 0;
}
