#include "fusion/estimation/odometry_options.hpp"

#include <string>

namespace omnislam::estimation {

Status OdometryOptions::validate() const {
  if (Status s = pose.validate(); !s) return fail("odometry." + s.message());
  if (Status s = ransac.validate(); !s) return fail("odometry." + s.message());
  if (Status s = triangulation.validate(); !s) return fail("odometry." + s.message());
  if (Status s = extrinsics_refinement.validate(); !s) return fail("odometry." + s.message());
  const std::string p = "odometry.";
  auto pos = [](double v) { return std::isfinite(v) && v > 0.0; };
  auto non_neg = [](double v) { return std::isfinite(v) && v >= 0.0; };
  auto fraction = [](double v) { return v >= 0.0 && v < 1.0; };
  if (min_init_points < 3) return fail(p + "min_init_points: must be >= 3");
  if (min_tracking_inliers < pose.min_inliers)
    return fail(p + "min_tracking_inliers: must be >= pose_optimizer.min_inliers");
  if (!(ransac_below_support >= 0.0 && ransac_below_support <= 1.0))
    return fail(p + "ransac_below_support: must be in [0, 1]");
  if (!pos(max_range_m)) return fail(p + "max_range_m: must be finite and > 0");
  if (max_track_views < 2) return fail(p + "max_track_views: must be >= 2");
  if (max_fused_ranges < 1) return fail(p + "max_fused_ranges: must be >= 1");
  if (!pos(refine_gate_rad)) return fail(p + "refine_gate_rad: must be finite and > 0");
  if (!pos(keyframe_max_interval_s)) return fail(p + "keyframe_max_interval_s: must be finite and > 0");
  if (!pos(keyframe_min_parallax_rad)) return fail(p + "keyframe_min_parallax_rad: must be finite and > 0");
  if (!(keyframe_inlier_ratio > 0.0 && keyframe_inlier_ratio <= 1.0))
    return fail(p + "keyframe_inlier_ratio: must be in (0, 1]");
  if (local_ba_keyframes != 0 && local_ba_keyframes < 2)
    return fail(p + "local_ba_keyframes: must be 0 (off) or >= 2");
  if (Status s = local_ba.validate(); !s) return fail("odometry." + s.message());
  if (!pos(init_min_parallax_rad)) return fail(p + "init_min_parallax_rad: must be finite and > 0");
  if (init_max_frames < 1) return fail(p + "init_max_frames: must be >= 1");
  if (!pos(init_ransac_threshold_rad)) return fail(p + "init_ransac_threshold_rad: must be finite and > 0");
  if (!pos(refind_window_rad)) return fail(p + "refind_window_rad: must be finite and > 0");
  if (refind_max_hamming < 0 || refind_max_hamming > 256) return fail(p + "refind_max_hamming: must be in [0, 256]");
  if (!(refind_ratio > 0.0 && refind_ratio <= 1.0)) return fail(p + "refind_ratio: must be in (0, 1]");
  if (reinit_lost_frames < 0) return fail(p + "reinit_lost_frames: must be >= 0 (0 = never)");
  if (!non_neg(max_extrapolation_s)) return fail(p + "max_extrapolation_s: must be finite and >= 0");
  if (!pos(reinit_accel_sigma_mps2)) return fail(p + "reinit_accel_sigma_mps2: must be finite and > 0");
  if (!pos(reinit_angular_accel_sigma_radps2))
    return fail(p + "reinit_angular_accel_sigma_radps2: must be finite and > 0");
  if (cull_min_checks < 1) return fail(p + "cull_min_checks: must be >= 1");
  if (!(cull_max_outlier_ratio > 0.0 && cull_max_outlier_ratio <= 1.0))
    return fail(p + "cull_max_outlier_ratio: must be in (0, 1]");
  if (cull_unseen_frames < 1) return fail(p + "cull_unseen_frames: must be >= 1");
  if (!fraction(guard_min_inlier_ratio)) return fail(p + "guard_min_inlier_ratio: must be in [0, 1)");
  if (!fraction(guard_min_inlier_drop)) return fail(p + "guard_min_inlier_drop: must be in [0, 1)");
  if (!pos(guard_max_accel_mps2)) return fail(p + "guard_max_accel_mps2: must be finite and > 0");
  if (!pos(guard_max_angular_accel_radps2)) return fail(p + "guard_max_angular_accel_radps2: must be finite and > 0");
  if (!non_neg(guard_min_jump_m)) return fail(p + "guard_min_jump_m: must be finite and >= 0");
  if (!non_neg(guard_min_jump_rad)) return fail(p + "guard_min_jump_rad: must be finite and >= 0");
  if (!(guard_jump_min_inlier_ratio >= 0.0 && guard_jump_min_inlier_ratio <= 1.0))
    return fail(p + "guard_jump_min_inlier_ratio: must be in [0, 1]");
  if (!(std::isfinite(guard_covariance_inflation) && guard_covariance_inflation >= 1.0))
    return fail(p + "guard_covariance_inflation: must be finite and >= 1");
  return ok_status();
}

}  // namespace omnislam::estimation
