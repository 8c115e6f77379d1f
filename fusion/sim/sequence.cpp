#include "fusion/sim/sequence.hpp"

#include <cassert>
#include <cmath>
#include <cstdint>
#include <limits>

#include <fmt/format.h>

#include "fusion/sim/procedural.hpp"

namespace omnislam::sim {

Status SequenceOptions::validate() const {
  if (rig.rig.cameras.empty() && !rig.rig.lidar) {
    return fail("sequence.rig: has neither cameras nor a LiDAR");
  }
  for (std::size_t i = 0; i < rig.rig.cameras.size(); ++i) {
    if (auto s = rig.rig.cameras[i].camera.validate(); !s) {
      return fail(fmt::format("sequence.rig.cameras[{}] ({}): {}", i, rig.rig.cameras[i].name,
                              s.message()));
    }
  }
  if (trajectory != "loop" && trajectory != "straight" && trajectory != "figure-eight" &&
      trajectory != "figure8") {
    return fail(fmt::format(
        "sequence.trajectory: unknown kind '{}' (expected loop, straight, figure-eight)",
        trajectory));
  }
  if (!(duration_s > 0.0 && duration_s <= 3600.0)) {
    return fail(fmt::format("sequence.duration_s: must be in (0, 3600] s, got {}", duration_s));
  }
  {
    // Every stamp (start + duration + the LiDAR's offsets, up to 2 s) must fit
    // in int64 ns: a start near INT64_MAX wrapped to negative stamps, exit 0.
    constexpr std::int64_t kMaxNs = std::numeric_limits<std::int64_t>::max();
    const std::int64_t span_ns = static_cast<std::int64_t>(std::ceil(duration_s * 1e9)) + 3'000'000'000LL;
    const std::int64_t start = trajectory_options.start_ns;
    if (start < 0 || start > kMaxNs - span_ns) {
      return fail(fmt::format(
          "sequence.start_ns: must be in [0, {}] so that start + duration ({} s) + 3 s fits in int64 ns, got {}",
          kMaxNs - span_ns, duration_s, start));
    }
  }
  if (!(camera_rate_hz > 0.0 && camera_rate_hz <= 200.0)) {
    return fail(fmt::format("sequence.camera_rate_hz: must be in (0, 200], got {}", camera_rate_hz));
  }
  if (!(lidar_rate_hz > 0.0 && lidar_rate_hz <= 100.0)) {
    return fail(fmt::format("sequence.lidar_rate_hz: must be in (0, 100], got {}", lidar_rate_hz));
  }
  if (std::llabs(lidar_offset_ns) > 1'000'000'000LL) {
    return fail(fmt::format("sequence.lidar_offset_ns: must be within +-1 s, got {}", lidar_offset_ns));
  }
  if (std::llabs(lidar_clock_offset_ns) > 1'000'000'000LL) {
    return fail(fmt::format("sequence.lidar_clock_offset_ns: must be within +-1 s, got {}",
                            lidar_clock_offset_ns));
  }
  if (auto s = exposure_steps.validate(); !s) return fail("sequence." + s.message());
  if (exposure_steps.enabled() && render.exposure * exposure_steps.max_gain > 4.0) {
    return fail(fmt::format("sequence.exposure_steps.max_gain: render.exposure x max_gain must be <= 4, got {}",
                            render.exposure * exposure_steps.max_gain));
  }
  if (auto s = calibration_error.validate(); !s) return fail("sequence." + s.message());
  if (rig.rig.lidar) {
    LidarModel m = rig.lidar;
    m.rate_hz = lidar_rate_hz;
    if (auto s = m.validate(); !s) return fail("sequence." + s.message());
  }
  if (auto s = render.validate(); !s) return fail("sequence." + s.message());
  return ok_status();
}

Result<Sequence> Sequence::create(const SequenceOptions& options) {
  if (auto s = options.validate(); !s) return s.error();
  Sequence seq;
  seq.options_ = options;
  seq.options_.rig.lidar.rate_hz = options.lidar_rate_hz;
  const double length = options.trajectory == "straight"
                            ? options.speed_mps * options.duration_s + 20.0
                            : options.path_length_m;
  auto traj = Trajectory::make(options.trajectory, length, options.speed_mps,
                               options.trajectory_options);
  if (!traj) return traj.error().context("sequence");
  seq.trajectory_ = std::move(*traj);
  WorldOptions wo = options.world;
  wo.seed = options.seed;
  wo.road_xy = seq.trajectory_.path_xy(1.0);
  auto world = World::generate(wo);
  if (!world) return world.error().context("sequence");
  seq.world_ = std::move(*world);
  for (const auto& c : options.rig.rig.cameras) {
    seq.rays_.emplace_back(c.camera, options.render.threads);
  }
  seq.calibration_rig_ = perturb_calibration(options.rig.rig, options.calibration_error, options.seed);
  const TimeNs t0 = seq.trajectory_.start_ns();
  const TimeNs t_end = t0 + static_cast<TimeNs>(std::llround(options.duration_s * 1e9));
  for (std::size_t i = 0; i < options.rig.rig.cameras.size(); ++i) {
    seq.exposure_steps_.push_back(
        make_exposure_steps(options.exposure_steps, options.seed, static_cast<int>(i), t0, t_end));
  }
  seq.frame_count_ = options.rig.rig.cameras.empty()
                         ? 0
                         : static_cast<std::int64_t>(std::floor(options.duration_s * options.camera_rate_hz + 1e-9));
  seq.scan_count_ = options.rig.rig.lidar
                        ? static_cast<std::int64_t>(std::floor(options.duration_s * options.lidar_rate_hz + 1e-9))
                        : 0;
  return seq;
}

TimeNs Sequence::frame_stamp_ns(std::int64_t k) const {
  return trajectory_.start_ns() +
         static_cast<TimeNs>(std::llround(static_cast<double>(k) * 1e9 / options_.camera_rate_hz));
}

TimeNs Sequence::scan_stamp_ns(std::int64_t k) const {
  return scan_true_start_ns(k) + options_.lidar_clock_offset_ns;
}

TimeNs Sequence::scan_true_start_ns(std::int64_t k) const {
  return trajectory_.start_ns() + options_.lidar_offset_ns +
         static_cast<TimeNs>(std::llround(static_cast<double>(k) * 1e9 / options_.lidar_rate_hz));
}

Frame Sequence::frame(std::int64_t k, bool with_range) const {
  assert(k >= 0 && k < frame_count_);
  Frame f;
  f.index = k;
  f.stamp_ns = frame_stamp_ns(k);
  f.T_world_rig = trajectory_.T_world_rig(f.stamp_ns);
  const auto& cams = options_.rig.rig.cameras;
  for (std::size_t i = 0; i < cams.size(); ++i) {
    const Eigen::Isometry3d T_world_cam = f.T_world_rig * cams[i].T_rig_cam;
    RenderOptions ro = options_.render;
    ro.seed = options_.seed;
    ro.camera_index = static_cast<int>(i);
    ro.frame_index = k;
    const double gain = exposure_gain_at(exposure_steps_[i], f.stamp_ns);
    if (gain != 1.0) ro.exposure *= gain;
    f.exposure_gain.push_back(gain);
    f.T_world_cam.push_back(T_world_cam);
    if (with_range) {
      f.ranges.emplace_back();
      f.images.push_back(render(world_, rays_[i], T_world_cam, ro, &f.ranges.back()));
    } else {
      f.images.push_back(render(world_, rays_[i], T_world_cam, ro));
    }
  }
  return f;
}

LidarScan Sequence::exact_scan(std::int64_t k) const {
  assert(k >= 0 && k < scan_count_ && options_.rig.rig.lidar);
  LidarModel m = options_.rig.lidar;
  m.range_noise_m = 0.0;
  LidarScan s = simulate_scan(world_, m, trajectory_, options_.rig.rig.lidar->T_rig_lidar,
                              scan_true_start_ns(k), options_.seed, options_.render.threads);
  s.stamp_ns += options_.lidar_clock_offset_ns;
  return s;
}

LidarScan Sequence::scan(std::int64_t k) const {
  assert(k >= 0 && k < scan_count_ && options_.rig.rig.lidar);
  LidarScan s = simulate_scan(world_, options_.rig.lidar, trajectory_, options_.rig.rig.lidar->T_rig_lidar,
                              scan_true_start_ns(k), options_.seed, options_.render.threads);
  s.stamp_ns += options_.lidar_clock_offset_ns;
  return s;
}

}  // namespace omnislam::sim
