// Where does the estimator's drift come from? The fusion-level simulator
// pipeline (tests/estimation/sim_pipeline.hpp: simulator -> tracker per
// camera -> depth -> PanoramicOdometry) run on one sequence four times in
// one invocation: as it is (the reference), with each track's true bearing
// in place of the tracker's (the tracker's drift along a track and its wrong
// tracks removed), with the true distance in place of the LiDAR range for
// the same features, and with both; dropDEG: without the tracks farther
// than DEG from the truth (a perfect outlier rejection); nearM: without the
// tracks of points nearer than M metres. Prints ATE, the drift breakdown (heading,
// tilt, path length) and each run's ratio to the reference, and how far the
// tracker's bearings are from the truth (RMS, the signed yaw in turns and on
// straights, tracks > 1 deg off).
//
//   bench_sim_oracle [--seed S] [--duration S] [--rate HZ] [--scale X] [--speed M/S]
//                    [--corner-radius M] [--tracker-config YAML] [--runs tracker,bearings,ranges,both] [--quiet]
//
// Default: the 300 m loop of the long tests (ladybug5 x0.25, 32-beam LiDAR,
// 7 m/s, 10 Hz, 42.857 s = 428 frames), seed 5; ~2-3 min per run.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

#include "sim_pipeline.hpp"

namespace {

using namespace omnislam;
using namespace omnislam::estimation;
namespace sp = omnislam::estimation::test;

void usage(std::FILE* to) {
  std::fprintf(to,
               "usage: bench_sim_oracle [--seed S] [--duration S] [--rate HZ] [--scale X] [--speed M/S]\n"
               "                        [--corner-radius M] [--tracker-config YAML] [--runs tracker,bearings,ranges,both] [--quiet]\n"
               "Runs the fusion-level simulator pipeline with the tracker's bearings and the LiDAR's ranges\n"
               "(tracker), and with the simulator's true bearings (bearings), true ranges for the same\n"
               "features (ranges) or both, or without the tracks farther than DEG from the truth (dropDEG,\n"
               "e.g. drop1), or without the tracks of points nearer than M metres (nearM, e.g. near5),\n"
               "and prints ATE, drift and ratios against the first run.\n"
               "Default: the 300 m loop (ladybug5 x0.25, 7 m/s, 10 Hz, 42.857 s), seed 5.\n");
}

struct Row {
  std::string name;
  sp::SimPipelineResult r;
  double se3_rmse = 0, se3_max = 0, sim3_rmse = 0;
  sp::DriftBreakdown d;
};

// Yaw rate of the ground truth at frame k [rad/s] (about the world's up).
double yaw_rate(const sp::SimPipelineResult& r, std::size_t k, double rate_hz) {
  if (k == 0) return 0.0;
  const Eigen::Matrix3d dR = r.T_world_rig_gt[k - 1].linear().transpose() * r.T_world_rig_gt[k].linear();
  const Eigen::Vector3d up_rig = r.T_world_rig_gt[k - 1].linear().transpose() * Eigen::Vector3d::UnitZ();
  const Eigen::AngleAxisd aa(dR);
  return (aa.angle() * aa.axis()).dot(up_rig) * rate_hz;
}

// The q-quantile of each bin's angles [arcsec], one column per bin ("-" when empty).
template <std::size_t N>
void print_quantiles_arcsec(const std::array<std::vector<float>, N>& bins, double q) {
  for (std::vector<float> e : bins) {
    if (e.empty()) {
      std::printf(" %9s", "-");
      continue;
    }
    const std::size_t j = std::min(e.size() - 1, static_cast<std::size_t>(q * static_cast<double>(e.size())));
    std::nth_element(e.begin(), e.begin() + static_cast<std::ptrdiff_t>(j), e.end());
    std::printf(" %9.1f", e[j] * 180.0 / M_PI * 3600.0);
  }
}

}  // namespace

int main(int argc, char** argv) {
  sp::SimPipelineOptions base;
  base.duration_s = 42.857;
  base.seed = 5;
  std::string runs = "tracker,bearings,ranges,both";
  bool quiet = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](const char* what) -> const char* {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "bench_sim_oracle: %s needs a value\n", what);
        std::exit(2);
      }
      return argv[++i];
    };
    auto number = [&](const char* what) {
      const char* v = value(what);
      char* end = nullptr;
      const double x = std::strtod(v, &end);
      if (end == v || *end != '\0' || !std::isfinite(x) || x < 0) {
        std::fprintf(stderr, "bench_sim_oracle: %s '%s' is not a non-negative number\n", what, v);
        std::exit(2);
      }
      return x;
    };
    if (a == "--help" || a == "-h") return usage(stdout), 0;
    if (a == "--seed") base.seed = static_cast<std::uint64_t>(number("--seed"));
    else if (a == "--duration") base.duration_s = number("--duration");
    else if (a == "--rate") base.camera_rate_hz = number("--rate");
    else if (a == "--scale") base.scale = number("--scale");
    else if (a == "--speed") base.speed_mps = number("--speed");
    else if (a == "--tracker-config") {
      const char* path = value("--tracker-config");
      auto tc = tracking::TrackerConfig::from_yaml_file(path);
      if (!tc) {
        std::fprintf(stderr, "bench_sim_oracle: --tracker-config: %s\n", tc.message().c_str());
        return 2;
      }
      base.tracker = *tc;
    }
    else if (a == "--corner-radius") base.corner_radius_m = number("--corner-radius");
    else if (a == "--runs") runs = value("--runs");
    else if (a == "--quiet") quiet = true;
    else {
      std::fprintf(stderr, "bench_sim_oracle: unknown argument '%s'\n", a.c_str());
      usage(stderr);
      return 2;
    }
  }
  std::vector<Row> rows;
  std::stringstream ss(runs);
  for (std::string name; std::getline(ss, name, ',');) {
    sp::SimPipelineOptions po = base;
    if (name == "tracker") {
    } else if (name == "bearings") {
      po.oracle_bearings = true;
    } else if (name == "ranges") {
      po.oracle_ranges = true;
    } else if (name == "both") {
      po.oracle_bearings = po.oracle_ranges = true;
    } else if (name.rfind("drop", 0) == 0 && std::strtod(name.c_str() + 4, nullptr) > 0.0) {
      po.oracle_drop_beyond_deg = std::strtod(name.c_str() + 4, nullptr);
    } else if (name.rfind("near", 0) == 0 && std::strtod(name.c_str() + 4, nullptr) > 0.0) {
      po.oracle_drop_nearer_m = std::strtod(name.c_str() + 4, nullptr);
    } else {
      std::fprintf(stderr,
                   "bench_sim_oracle: --runs: unknown run '%s' (tracker, bearings, ranges, both, dropDEG, nearM)\n",
                   name.c_str());
      return 2;
    }
    if (!quiet) std::fprintf(stderr, "bench_sim_oracle: run '%s' (seed %llu, %.1f s at %.0f Hz)...\n", name.c_str(),
                             static_cast<unsigned long long>(po.seed), po.duration_s, po.camera_rate_hz);
    Row row;
    row.name = name;
    row.r = sp::run_sim_pipeline(po);
    if (!row.r.ok) {
      std::fprintf(stderr, "bench_sim_oracle: run '%s' failed: %s\n", name.c_str(), row.r.error.c_str());
      return 1;
    }
    const sp::AlignedErrors e = sp::aligned_errors(row.r, false);
    row.se3_rmse = e.rmse();
    row.se3_max = e.max();
    row.sim3_rmse = sp::ate_rmse(row.r, true);
    row.d = sp::drift_breakdown(row.r);
    rows.push_back(std::move(row));
  }
  if (rows.empty()) return usage(stderr), 2;

  std::printf("seed %llu, %.3f s at %.1f Hz, ladybug5 x%.2f, %.0f m loop at %.1f m/s, corner radius %.1f m\n",
              static_cast<unsigned long long>(base.seed), base.duration_s, base.camera_rate_hz, base.scale,
              base.path_length_m, base.speed_mps, base.corner_radius_m);
  std::printf("%-9s %6s %5s %4s %4s | %-17s %8s | %9s %9s %8s | ratio RMSE / yaw (vs %s)\n", "run", "frames", "track",
              "lost", "degr", "SE(3) RMSE / max", "Sim(3)", "end yaw", "end tilt", "length", rows[0].name.c_str());
  for (const Row& x : rows) {
    std::printf("%-9s %6zu %5zu %4zu %4zu | %7.4f / %7.4f m %8.4f | %+8.3f° %8.3f° %8.5f | %5.2f / %5.2f\n",
                x.name.c_str(), x.r.frames, x.r.tracked, x.r.lost, x.r.degraded, x.se3_rmse, x.se3_max, x.sim3_rmse,
                x.d.final_yaw_error_deg, x.d.final_tilt_error_deg, x.d.length_ratio, x.se3_rmse / rows[0].se3_rmse,
                std::abs(rows[0].d.final_yaw_error_deg) > 1e-9 ? x.d.final_yaw_error_deg / rows[0].d.final_yaw_error_deg
                                                                : 0.0);
  }
  // The tracker's bearings against the truth (the same in every run that
  // uses the tracker's tracks; from the first run).
  const sp::SimPipelineResult& r = rows[0].r;
  const std::size_t cams = r.frames ? r.bearing_error.tracks.size() / r.frames : 0;
  double sq[2] = {0, 0}, yaw[2] = {0, 0};
  std::size_t good[2] = {0, 0}, tracks = 0, wrong = 0;
  std::vector<double> yaw_per_camera(cams, 0.0);
  std::vector<std::size_t> good_per_camera(cams, 0);
  constexpr double kTurningRadPerS = 0.1;
  for (std::size_t k = 1; k < r.frames; ++k) {
    const int turning = std::abs(yaw_rate(r, k, base.camera_rate_hz)) > kTurningRadPerS;
    for (std::size_t c = 0; c < cams; ++c) {
      const std::size_t j = k * cams + c;
      const std::size_t g = r.bearing_error.tracks[j] - r.bearing_error.wrong_tracks[j];
      sq[turning] += r.bearing_error.sum_sq_rad2[j];
      yaw[turning] += r.bearing_error.sum_yaw_rad[j];
      good[turning] += g;
      tracks += r.bearing_error.tracks[j];
      wrong += r.bearing_error.wrong_tracks[j];
      if (turning) yaw_per_camera[c] += r.bearing_error.sum_yaw_rad[j], good_per_camera[c] += g;
    }
  }
  constexpr double kArcsec = 180.0 / M_PI * 3600.0;
  std::printf("tracks > 1 deg off the truth: %.2f %% of %zu track observations (the rest below)\n",
              tracks ? 100.0 * static_cast<double>(wrong) / static_cast<double>(tracks) : 0.0, tracks);
  for (int t = 0; t < 2; ++t)
    std::printf("tracker bearings vs truth, %s: %zu observations, RMS %.1f\", mean signed yaw %+.2f\"\n",
                t ? "turning (|yaw rate| > 0.1 rad/s)" : "straight", good[t],
                good[t] ? std::sqrt(sq[t] / static_cast<double>(good[t])) * kArcsec : 0.0,
                good[t] ? yaw[t] / static_cast<double>(good[t]) * kArcsec : 0.0);
  const char* bin_names[] = {"0", "1", "2-3", "4-7", "8-15", "16-31", "32+"};
  std::printf("by track age [frames]:   ");
  for (const char* b : bin_names) std::printf(" %9s", b);
  std::printf("\n  observations:          ");
  const auto& be = r.bearing_error;
  for (int b = 0; b < be.kAgeBins; ++b) std::printf(" %9zu", be.age_good[b] + be.age_wrong[b]);
  std::printf("\n  > 1 deg off [%%]:       ");
  for (int b = 0; b < be.kAgeBins; ++b)
    std::printf(" %9.2f", be.age_good[b] + be.age_wrong[b]
                              ? 100.0 * static_cast<double>(be.age_wrong[b]) / static_cast<double>(be.age_good[b] + be.age_wrong[b])
                              : 0.0);
  std::printf("\n  RMS of the rest [\"]:    ");
  for (int b = 0; b < be.kAgeBins; ++b)
    std::printf(" %9.1f", be.age_good[b] ? std::sqrt(be.age_sum_sq_rad2[b] / static_cast<double>(be.age_good[b])) * kArcsec : 0.0);
  for (const double q : {0.5, 0.9, 0.99}) {
    std::printf("\n  all, p%-4.0f [\"]:         ", q * 100);
    print_quantiles_arcsec(be.age_error_rad, q);
  }
  std::printf("\n");
  std::printf("after one frame, by the true distance [m]:");
  const char* range_names[] = {"0-5", "5-10", "10-20", "20+", "sky"};
  for (const char* b : range_names) std::printf(" %9s", b);
  std::printf("\n  observations:                           ");
  for (const auto& e : be.one_frame_error_rad_by_range) std::printf(" %9zu", e.size());
  for (const double q : {0.5, 0.9}) {
    std::printf("\n  p%-4.0f [\"]:                             ", q * 100);
    print_quantiles_arcsec(be.one_frame_error_rad_by_range, q);
  }
  std::printf("\n");
  std::printf("mean signed yaw per camera while turning [\"]:");
  for (std::size_t c = 0; c < cams; ++c)
    std::printf(" %+.2f", good_per_camera[c] ? yaw_per_camera[c] / static_cast<double>(good_per_camera[c]) * kArcsec : 0.0);
  std::printf("\n");
  return 0;
}
