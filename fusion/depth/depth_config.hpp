// Settings of LiDAR depth registration (YAML section `depth:`; every key is
// documented here and in docs/depth-registration.md). Units: metres,
// radians, nanoseconds, as the names say.
#pragma once

#include <cstdint>
#include <string>

#include "common/core/result.hpp"

namespace omnislam::depth {

/// Which angular index to build over the bearings of one camera's points.
enum class IndexKind {
  kGrid,    ///< uniform grid on the stereographic plane of the camera (default, faster)
  kKdTree,  ///< FLANN kd-tree on unit bearing vectors
};

struct DepthConfig {
  // --- neighbourhood ---------------------------------------------------
  /// angular_radius_rad: radius of the cone around a feature's bearing in
  /// which LiDAR points are gathered [rad], when the beam spacing of the
  /// scan is unknown (no ring field) or radius_per_beam_spacing is 0.
  double angular_radius_rad = 0.02;
  /// radius_per_beam_spacing: when the scan has rings, radius = this factor x
  /// the median vertical beam spacing measured in the scan (>= 1 puts two
  /// rings in every neighbourhood, which a plane needs), clamped to
  /// [min_angular_radius_rad, max_angular_radius_rad]. 0 = always use
  /// angular_radius_rad.
  double radius_per_beam_spacing = 1.2;
  double min_angular_radius_rad = 0.004;  ///< lower clamp of the adaptive radius [rad]
  double max_angular_radius_rad = 0.05;   ///< upper clamp of the adaptive radius [rad]
  /// index: "grid" (stereographic grid) or "kdtree" (FLANN on bearings).
  IndexKind index = IndexKind::kGrid;
  /// widen_factor: a neighbourhood that is too sparse (or all on one beam)
  /// is gathered once more with radius x this factor (capped at
  /// max_angular_radius_rad). 1 = no second try.
  double widen_factor = 2.0;

  // --- range layers ------------------------------------------------------
  /// Neighbours are sorted by range and cut into layers at every gap
  /// between consecutive ranges larger than max(split_gap_abs_m,
  /// split_gap_rel x range) [m], [-].
  double split_gap_abs_m = 0.3;
  double split_gap_rel = 0.15;

  /// edge_cone_fraction: the ray takes the range layer (the neighbours
  /// split at every such gap) of the LiDAR point nearest to it. When a point
  /// of another layer lies within this fraction of the neighbourhood radius
  /// of the ray, the ray runs along an occlusion edge and gets no depth
  /// (OCCLUSION_EDGE) [-]. 0 = no edge test (the nearest point's layer).
  double edge_cone_fraction = 0.2;
  /// edge_parallax: the edge test allows for the parallax between the
  /// LiDAR's and the camera's centres: background the LiDAR saw beside a
  /// nearer object may be hidden behind it for the camera (shifted by
  /// |L_perp| x (1/r_front - 1/r_background) rad, L = the LiDAR's centre in
  /// the camera frame); such background near the ray is an edge too.
  bool edge_parallax = true;

  // --- acceptance --------------------------------------------------------
  /// min_support: fewest points of the ray's layer (plane inliers) for a depth.
  int min_support = 5;
  /// Plane fit RMS residual limit: max(max_plane_rms_m, max_plane_rms_rel x range) [m], [-].
  double max_plane_rms_m = 0.03;
  double max_plane_rms_rel = 0.002;
  /// max_incidence_rad: largest angle between the ray and the plane normal;
  /// beyond it the ray grazes the plane (GRAZING) [rad].
  double max_incidence_rad = 1.48;  // 85 deg
  /// Foreground range spread (max - min) limit: max(max_spread_m,
  /// max_spread_rel x median range) [m], [-]. Beyond it: SPREAD.
  double max_spread_m = 0.5;
  double max_spread_rel = 0.3;
  /// LiDAR points (and intersections) outside [min_range_m, max_range_m]
  /// from the camera are not used (OUT_OF_RANGE) [m].
  double min_range_m = 0.3;
  double max_range_m = 120.0;
  /// max_scan_age_ns: a scan whose sweep interval is farther than this from
  /// the camera exposure is stale (STALE_SCAN) [ns].
  std::int64_t max_scan_age_ns = 100'000'000;
  /// The LiDAR's clock minus the cameras' [ns]: a scan stamped t started
  /// at t - lidar_clock_offset_ns on the cameras' clock (add_scan corrects
  /// the stamp; per-point offsets are relative to it and unchanged). E.g.
  /// -30'000'000 for a LiDAR whose stamps are 30 ms early. |.| <= 10 s.
  std::int64_t lidar_clock_offset_ns = 0;

  // --- uncertainty (sigma_m) --------------------------------------------
  /// edge_sigma_factor: a ray with a point of another range layer in its
  /// neighbourhood (beyond the edge cone) may meet that surface instead:
  /// sigma_m^2 += (this x gap x edge cone / that point's angle)^2, gap = the
  /// range difference to it [-]. 0 = off.
  double edge_sigma_factor = 1.0;
  /// Floor of the LiDAR range noise added to the fit's own estimate [m].
  double range_noise_floor_m = 0.01;
  /// 1-sigma angular error of a feature bearing (about 1 px / f) [rad].
  double bearing_sigma_rad = 0.001;

  // --- motion ------------------------------------------------------------
  /// De-skew: the sweep is split into bins of this length; every point of a
  /// bin moves with the bin's pose [ns]. 0 = one pose per point.
  std::int64_t deskew_bin_ns = 500'000;
  /// Poses are extrapolated at constant velocity at most this far beyond
  /// the newest (or before the oldest) known pose [ns]. A scan whose sweep
  /// or exposure is not covered is not de-skewed at all, so this must reach
  /// from the newest pose the pipeline has when a frame's features arrive
  /// (the previous frame's: one camera period before the exposure) to the
  /// end of the sweep covering the exposure (up to one LiDAR period after
  /// it): 167 + 167 ms with a 6 Hz camera and a 6 Hz LiDAR, 167 + 100 ms
  /// with a 10 Hz LiDAR. 200 ms (before 2026-12-18) left every scan of the
  /// 6 Hz rigs uncorrected (docs/depth-registration.md).
  std::int64_t max_extrapolation_ns = 400'000'000;
  /// Scans kept for time association.
  int scan_buffer = 4;

  /// Checks every field; the error names the key ("depth.min_support: ...").
  Status validate() const;
};

/// Reads the `depth:` section of a YAML file (missing section = defaults;
/// unknown keys are errors naming the file and the key).
Result<DepthConfig> read_depth_config(const std::string& path);
/// Same, from YAML text; `source` names it in errors.
Result<DepthConfig> parse_depth_config(const std::string& text, const std::string& source);

}  // namespace omnislam::depth
