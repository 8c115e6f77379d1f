// omnislam-simulate: a thin shell over omnislam::sim (fusion/sim): builds a
// rig (preset or rig YAML), a trajectory and a procedural world, renders
// every frame and LiDAR sweep and writes an EuRoC/Kalibr dataset folder.
// See docs/simulator.md.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>

#include <unistd.h>  // isatty

#include <fmt/format.h>

#include "common/core/cli.hpp"
#include "fusion/sim/dataset_writer.hpp"
#include "fusion/sim/presets.hpp"
#include "fusion/sim/sequence.hpp"

namespace {

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop = true; }

struct Arguments {
  std::string preset = "ladybug5";
  std::string rig_path;
  double scale = 0.25;
  double duration_s = 30.0;
  std::string trajectory = "loop";
  double length_m = 300.0;
  double speed_mps = 7.0;
  double corner_radius_m = 0.0;  // [S] loop corner radius (0 = default shape)
  std::uint64_t seed = 1;
  std::string out;
  int lidar_beams = 32;
  double lidar_min_deg = -25.0, lidar_max_deg = 15.0;
  int lidar_columns = 1024;
  double lidar_noise_m = 0.02, lidar_dropout = 0.01, lidar_max_range_m = 100.0;
  bool lidar_instantaneous = false;
  bool no_lidar = false;
  double camera_rate_hz = 10.0;
  double lidar_offset_ms = 0.0;
  double noise = 2.0;
  bool vignetting = false;
  bool depth_maps = false;
  bool lidar_exact = false;
  int threads = 0;
  long long start_ns = omnislam::sim::kDefaultStartNs;
  double height_m = 1.8;
  bool force = false;
  std::string contact_sheet;
  long long contact_frame = 0;
  int contact_width = 1200;
  // --- real-sensor effects ([S]; all off by default) ---
  double lidar_rate_hz = 0.0;  // 0 = the camera rate
  double lidar_clock_offset_ms = 0.0;
  double exposure_steps_s = 0.0;
  double exposure_min = 0.6, exposure_max = 1.4;
  bool calib_error = false;
  double calib_camera_deg = 0.15, calib_camera_m = 0.005, calib_lidar_deg = 0.15, calib_lidar_m = 0.01;
};

}  // namespace

int main(int argc, char** argv) {
  using namespace omnislam;
  Arguments a;
  CLI::App app{
      "omnislam-simulate: render a camera rig (+ spinning LiDAR) driving through a procedural, "
      "seeded world and write an EuRoC/Kalibr dataset folder with ground truth "
      "(docs/simulator.md)."};
  app.add_option("--preset", a.preset,
                 "rig preset: ladybug5, theta_dual, stereo_pinhole, nuscenes6 (ignored with --rig)")
      ->capture_default_str();
  app.add_option("--rig", a.rig_path,
                 "rig YAML (omnislam_rig_version: 1) instead of a preset; its lidar: entry, if "
                 "any, places the LiDAR");
  app.add_option("--scale", a.scale, "preset resolution factor in (0, 4] (not used with --rig)")
      ->capture_default_str();
  app.add_option("--duration", a.duration_s, "sequence length, s")->capture_default_str();
  app.add_option("--trajectory", a.trajectory, "loop, straight or figure-eight")
      ->capture_default_str();
  app.add_option("--length", a.length_m, "loop / figure-eight length, m")->capture_default_str();
  app.add_option("--speed", a.speed_mps, "mean speed, m/s")->capture_default_str();
  app.add_option("--corner-radius", a.corner_radius_m, "loop corner radius, m (0 = a quarter of the short side)");
  app.add_option("--height", a.height_m, "rig height above the ground, m")->capture_default_str();
  app.add_option("--seed", a.seed, "seed of the world, noise and LiDAR")->capture_default_str();
  app.add_option("--out", a.out, "output folder (created; must be empty unless --force)")
      ->required();
  app.add_flag("--force", a.force, "write into a non-empty output folder");
  app.add_option("--camera-rate", a.camera_rate_hz, "camera rate, Hz (also the LiDAR's unless --lidar-rate)")
      ->capture_default_str();
  app.add_option("--lidar-offset-ms", a.lidar_offset_ms,
                 "phase of the LiDAR: sweep 0 starts this long after frame 0, ms")
      ->capture_default_str();
  app.add_option("--lidar-beams", a.lidar_beams, "LiDAR beams")->capture_default_str();
  app.add_option("--lidar-min-elevation", a.lidar_min_deg, "lowest beam elevation, deg")
      ->capture_default_str();
  app.add_option("--lidar-max-elevation", a.lidar_max_deg, "highest beam elevation, deg")
      ->capture_default_str();
  app.add_option("--lidar-columns", a.lidar_columns, "firings per revolution")
      ->capture_default_str();
  app.add_option("--lidar-noise", a.lidar_noise_m, "LiDAR range noise sigma, m")
      ->capture_default_str();
  app.add_option("--lidar-dropout", a.lidar_dropout, "probability a LiDAR return is lost")
      ->capture_default_str();
  app.add_option("--lidar-max-range", a.lidar_max_range_m, "LiDAR max range, m")
      ->capture_default_str();
  app.add_flag("--lidar-instantaneous", a.lidar_instantaneous,
               "every point of a sweep at the sweep stamp (no motion skew)");
  app.add_flag("--no-lidar", a.no_lidar, "cameras only");
  app.add_option("--noise", a.noise, "image noise sigma, grey levels")->capture_default_str();
  app.add_flag("--vignetting", a.vignetting, "darken images towards the edge of the field of view");
  app.add_flag("--depth-maps", a.depth_maps,
               "also write mav0/cam<i>/depth/<ns>.png (16-bit range along the ray, mm)");
  app.add_flag("--lidar-exact", a.lidar_exact,
               "also write mav0/lidar0/exact/<ns>.bin: the same points without range noise");
  app.add_option("--threads", a.threads, "render threads (0 = all cores)")->capture_default_str();
  app.add_option("--start-ns", a.start_ns, "stamp of the first frame, ns since the epoch")
      ->capture_default_str();
  app.add_option("--contact-sheet", a.contact_sheet,
                 "also write one PNG with every camera of frame --contact-frame side by side");
  app.add_option("--contact-frame", a.contact_frame, "frame index for --contact-sheet")
      ->capture_default_str();
  app.add_option("--contact-width", a.contact_width, "width of the contact sheet, px")
      ->check(CLI::Range(64, 8192))
      ->capture_default_str();
  // --- real-sensor effects ([S]) ---
  app.add_option("--lidar-rate", a.lidar_rate_hz,
                 "LiDAR sweep (spin) rate, Hz, independent of the cameras (default: the camera rate)");
  app.add_option("--lidar-clock-offset-ms", a.lidar_clock_offset_ms,
                 "LiDAR clock error: its stamps = true sweep start + this, ms (points keep their true times)")
      ->capture_default_str();
  app.add_option("--exposure-steps", a.exposure_steps_s,
                 "per-camera auto-exposure steps: mean interval between a camera's gain steps, s (0 = off)")
      ->capture_default_str();
  app.add_option("--exposure-min", a.exposure_min, "smallest gain after an exposure step")
      ->capture_default_str();
  app.add_option("--exposure-max", a.exposure_max, "largest gain after an exposure step")
      ->capture_default_str();
  app.add_flag("--calib-error", a.calib_error,
               "write rig.yaml with a seeded calibration error (magnitudes below; the truth in rig_true.yaml)");
  auto* calib_cd = app.add_option("--calib-error-camera-deg", a.calib_camera_deg,
                                  "calibration error: rotation of each camera, deg (implies --calib-error)")
                       ->capture_default_str();
  auto* calib_cm = app.add_option("--calib-error-camera-m", a.calib_camera_m,
                                  "calibration error: translation of each camera, m (implies --calib-error)")
                       ->capture_default_str();
  auto* calib_ld = app.add_option("--calib-error-lidar-deg", a.calib_lidar_deg,
                                  "calibration error: rotation of the LiDAR, deg (implies --calib-error)")
                       ->capture_default_str();
  auto* calib_lm = app.add_option("--calib-error-lidar-m", a.calib_lidar_m,
                                  "calibration error: translation of the LiDAR, m (implies --calib-error)")
                       ->capture_default_str();
  if (auto r = cli::parse(app, argc, argv)) return *r;
  a.calib_error = a.calib_error || calib_cd->count() || calib_cm->count() || calib_ld->count() ||
                  calib_lm->count();

  auto error = [](const std::string& m) {
    std::fprintf(stderr, "omnislam-simulate: %s\n", m.c_str());
    return 2;
  };
  // Library errors name their config key; say which option sets it.
  auto option_error = [&](const std::string& m) {
    static const std::pair<const char*, const char*> keys[] = {
        {"lidar.beams", "--lidar-beams"},
        {"lidar.min_elevation_deg", "--lidar-min-elevation / --lidar-max-elevation"},
        {"lidar.azimuth_steps", "--lidar-columns"},
        {"lidar.rate_hz", "--lidar-rate / --camera-rate"},
        {"lidar.range_noise_m", "--lidar-noise"},
        {"lidar.dropout_prob", "--lidar-dropout"},
        {"lidar.min_range_m", "--lidar-max-range"},
        {"sequence.trajectory", "--trajectory"},
        {"trajectory length", "--length"},
        {"trajectory speed", "--speed"},
        {"trajectory height_m", "--height"},
        {"trajectory corner_radius_m", "--corner-radius"},
        {"sequence.start_ns", "--start-ns"},
        {"sequence.duration_s", "--duration"},
        {"sequence.camera_rate_hz", "--camera-rate"},
        {"sequence.lidar_rate_hz", "--lidar-rate / --camera-rate"},
        {"sequence.lidar_offset_ns", "--lidar-offset-ms"},
        {"sequence.lidar_clock_offset_ns", "--lidar-clock-offset-ms"},
        {"exposure_steps.mean_interval_s", "--exposure-steps"},
        {"exposure_steps.min_gain", "--exposure-min"},
        {"exposure_steps.max_gain", "--exposure-max"},
        {"exposure_steps.min_change", "--exposure-min / --exposure-max"},
        {"calibration_error.camera_rotation_deg", "--calib-error-camera-deg"},
        {"calibration_error.camera_translation_m", "--calib-error-camera-m"},
        {"calibration_error.lidar_rotation_deg", "--calib-error-lidar-deg"},
        {"calibration_error.lidar_translation_m", "--calib-error-lidar-m"},
        {"render.noise_sigma", "--noise"},
    };
    for (const auto& [key, option] : keys) {
      if (m.find(key) != std::string::npos) return error(std::string(option) + ": " + m);
    }
    return error(m);
  };
  if (!(a.duration_s > 0.0)) return error(fmt::format("--duration: must be > 0 s, got {}", a.duration_s));
  if (a.threads < 0) return error(fmt::format("--threads: must be >= 0, got {}", a.threads));
  if (a.start_ns < 0) return error(fmt::format("--start-ns: must be >= 0, got {}", a.start_ns));

  Result<sim::SimRig> rig = fail("");
  if (!a.rig_path.empty()) {
    rig = sim::load_rig(a.rig_path);
    if (!rig) return error("--rig: " + rig.message());
  } else {
    rig = sim::make_preset(a.preset, a.scale);
    if (!rig) return error((a.scale > 0.0 && a.scale <= 4.0 ? "--preset: " : "--scale: ") + rig.message());
  }
  if (a.no_lidar) rig->rig.lidar.reset();
  sim::LidarModel& lm = rig->lidar;
  lm.beams = a.lidar_beams;
  lm.min_elevation_deg = a.lidar_min_deg;
  lm.max_elevation_deg = a.lidar_max_deg;
  lm.azimuth_steps = a.lidar_columns;
  lm.range_noise_m = a.lidar_noise_m;
  lm.dropout_prob = a.lidar_dropout;
  lm.max_range_m = a.lidar_max_range_m;
  lm.instantaneous = a.lidar_instantaneous;
  if (auto s = lm.validate(); !s && rig->rig.lidar) return option_error(s.message());

  sim::SequenceOptions so;
  so.rig = *rig;
  so.trajectory = a.trajectory;
  so.path_length_m = a.length_m;
  so.speed_mps = a.speed_mps;
  so.trajectory_options.start_ns = a.start_ns;
  so.trajectory_options.height_m = a.height_m;
  so.trajectory_options.corner_radius_m = a.corner_radius_m;
  so.duration_s = a.duration_s;
  so.camera_rate_hz = a.camera_rate_hz;
  so.lidar_rate_hz = a.camera_rate_hz;
  so.lidar_offset_ns = static_cast<TimeNs>(std::llround(a.lidar_offset_ms * 1e6));
  // --- real-sensor effects ([S]) ---
  if (a.lidar_rate_hz != 0.0) so.lidar_rate_hz = a.lidar_rate_hz;
  so.lidar_clock_offset_ns = static_cast<TimeNs>(std::llround(a.lidar_clock_offset_ms * 1e6));
  so.exposure_steps.mean_interval_s = a.exposure_steps_s;
  so.exposure_steps.min_gain = a.exposure_min;
  so.exposure_steps.max_gain = a.exposure_max;
  so.exposure_steps.min_change = std::min(so.exposure_steps.min_change, 0.5 * (a.exposure_max - a.exposure_min));
  if (a.calib_error) {
    so.calibration_error = {a.calib_camera_deg, a.calib_camera_m, a.calib_lidar_deg, a.calib_lidar_m};
  }
  so.seed = a.seed;
  so.render.noise_sigma = a.noise;
  so.render.vignetting = a.vignetting;
  so.render.threads = a.threads;

  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::exists(a.out, ec) && !fs::is_empty(a.out, ec) && !a.force) {
    return error(fmt::format("--out: folder '{}' is not empty (use --force to write into it)", a.out));
  }

  const auto t0 = std::chrono::steady_clock::now();
  auto seq = sim::Sequence::create(so);
  if (!seq) return option_error(seq.message());
  const double setup_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::fprintf(stderr, "omnislam-simulate: %s, %zu cameras, %s %.0f m, %lld frames, %lld scans, "
               "%zu objects (setup %.2f s)\n",
               so.rig.name.c_str(), so.rig.rig.cameras.size(), seq->trajectory().kind().c_str(),
               seq->trajectory().length_m(), static_cast<long long>(seq->frame_count()),
               static_cast<long long>(seq->scan_count()),
               seq->world().boxes().size() + seq->world().cylinders().size(), setup_s);

  if (!a.contact_sheet.empty()) {
    if (a.contact_frame < 0 || a.contact_frame >= seq->frame_count()) {
      return error(fmt::format("--contact-frame: must be in [0, {}), got {}", seq->frame_count(),
                               a.contact_frame));
    }
    const auto frame = seq->frame(a.contact_frame);
    const int per_row = frame.images.size() == 6 ? 3 : 2;
    if (auto s = sim::write_contact_sheet(frame.images, a.contact_sheet,
                                         a.contact_width / per_row, per_row); !s) {
      return error("--contact-sheet: " + s.message());
    }
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  std::string cmdline;
  for (int i = 0; i < argc; ++i) cmdline += (i ? " " : "") + std::string(argv[i]);
  sim::DatasetWriteOptions wo;
  wo.depth_maps = a.depth_maps;
  wo.lidar_exact = a.lidar_exact;
  wo.stop = &g_stop;
  wo.provenance = {{"command", cmdline},
                   {"preset", a.rig_path.empty() ? a.preset : "none"},
                   {"scale", a.rig_path.empty() ? fmt::format("{}", a.scale) : "1"}};
  // Progress: rewritten in place on a terminal; into a log (not a
  // terminal) one line per 10 % instead of one per item.
  const bool tty = isatty(fileno(stderr)) != 0;
  int last_decile = -1;
  wo.progress = [&](std::int64_t done, std::int64_t total) {
    const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double pct = 100.0 * done / std::max<std::int64_t>(total, 1);
    if (!tty) {
      const int decile = static_cast<int>(pct / 10.0);
      if (decile == last_decile) return;
      last_decile = decile;
    }
    std::fprintf(stderr, "%somnislam-simulate: %lld/%lld (%.0f %%), %.1f s%s", tty ? "\r" : "",
                 static_cast<long long>(done), static_cast<long long>(total), pct, el, tty ? "" : "\n");
    std::fflush(stderr);
  };
  const auto status = sim::write_dataset(*seq, a.out, wo);
  if (tty) std::fprintf(stderr, "\n");
  if (!status) {
    std::fprintf(stderr, "omnislam-simulate: %s\n", status.message().c_str());
    return g_stop ? 130 : 1;
  }
  const double total_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::int64_t pixels = 0;
  for (const auto& c : so.rig.rig.cameras) pixels += static_cast<std::int64_t>(c.camera.width()) * c.camera.height();
  std::fprintf(stderr,
               "omnislam-simulate: wrote %s in %.2f s (%.1f ms per frame of %zu images, %.2f Mpixel/s "
               "incl. PNG)\n",
               a.out.c_str(), total_s, 1e3 * total_s / std::max<std::int64_t>(seq->frame_count(), 1),
               so.rig.rig.cameras.size(), pixels * seq->frame_count() / total_s * 1e-6);
  return 0;
}
