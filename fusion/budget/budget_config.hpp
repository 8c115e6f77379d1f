// Settings of the feature-budget manager (fusion/budget/budget_manager.hpp).
// Every field is documented here once (docs/budget.md lists them with their
// defaults); validate() names the bad key ("budget.total_budget: ...").
// Loadable from the `budget:` section of a YAML file with the field names as
// keys; missing keys keep their defaults, unknown keys are errors.
#pragma once

#include <string>
#include <vector>

#include "common/core/result.hpp"

namespace omnislam::budget {

struct BudgetConfig {
  // --- the budget -----------------------------------------------------------
  /// B: most features selected per frame over all cameras; the per-camera
  /// quotas published to the trackers never sum to more. 0 = no limit: every
  /// feature is passed on (still de-duplicated) and every camera's quota is
  /// unlimited_quota.
  int total_budget = 600;
  /// Floor of every rig camera's quota [features]: a camera with nothing
  /// trackable (blank wall, blinded lens) still publishes this many, so it is
  /// noticed when the scene changes. When B < N x min_quota the floor is B / N.
  /// 0 = no floor: a camera with quota 0 publishes nothing and cannot come back.
  int min_quota = 20;
  /// Quota = this x the camera's selected share (at least min_quota), scaled
  /// down so that the quotas sum to at most B: the spare of cameras that did
  /// not fill their share becomes headroom for the others.
  double quota_headroom = 1.25;
  /// The quota published for every camera when total_budget = 0 (the
  /// tracker's own default, tracker.default_quota).
  int unlimited_quota = 400;

  // --- per-camera share (weight) ----------------------------------------------
  /// A camera whose tracker has fewer live features than this
  /// (FeatureSet.num_candidates) counts as having no texture: weight 0, its
  /// quota falls to min_quota.
  int blind_candidates = 15;
  /// Texture factor = min(1, num_candidates / full_texture_candidates).
  int full_texture_candidates = 150;
  /// Cameras whose recent inlier ratio (optimiser feedback) is below this get
  /// weight 0 (a camera that sees only moving things or a wrong calibration).
  double blind_inlier_ratio = 0.1;
  /// A camera that has been blind (see above, or absent from the frame) for
  /// this many frames in a row loses its share at once (before that it decays
  /// with share_smoothing), so its quota falls to min_quota.
  int blind_frames = 2;
  /// Weight exponent of the recent inlier ratio (0 = ignore the feedback).
  double weight_inlier = 1.0;
  /// Weight factor 1 + weight_age x (mean of min(age, age_full_frames) / age_full_frames).
  double weight_age = 0.5;
  /// Weight factor 1 + weight_depth x (fraction of the camera's features with DEPTH_OK).
  double weight_depth = 1.0;
  /// Weight factor coverage_floor + (1 - coverage_floor) x the camera's unique
  /// coverage (its occupied sphere cells, each shared cell counted 1/k for k
  /// cameras in it, over its occupied cells): a camera that only sees what
  /// others see gets less.
  double coverage_floor = 0.3;
  /// Exponential smoothing of the share, 0..1 (1 = no smoothing): share_k =
  /// (1 - a) share_{k-1} + a raw_share_k. 0.5 halves a lost camera's share
  /// per frame.
  double share_smoothing = 0.5;
  /// Exponential smoothing of a camera's inlier ratio from the feedback, 0..1.
  double inlier_smoothing = 0.5;

  // --- features within a camera ---------------------------------------------
  /// Rows of the equal-area sphere grid (rig frame, z bands of equal height;
  /// about 2.5 x rows^2 cells of ~2/rows rad) used for the spread.
  int sphere_rows = 16;
  /// Feature score: FAST score term weight_fast x s / (s + fast_score_ref).
  double weight_fast = 1.0;
  double fast_score_ref = 50.0;
  /// Feature score: + score_age x min(age, age_full_frames) / age_full_frames.
  double score_age = 1.0;
  /// Tracks older than this count as fully established [frames].
  int age_full_frames = 10;
  /// Feature score: + score_depth when the feature has DEPTH_OK.
  double score_depth = 1.0;
  /// Feature score: + score_near for DEPTH_OK features nearer than near_range_m
  /// (they constrain translation most; far ones constrain rotation).
  double score_near = 0.5;
  double near_range_m = 10.0;
  /// Feature score: + score_inlier when the last feedback listed it as an
  /// inlier, - score_outlier when as an outlier.
  double score_inlier = 1.0;
  double score_outlier = 3.0;

  // --- de-duplication across cameras ------------------------------------------
  /// Two features of different cameras whose rig-frame bearings are within
  /// this angle are one scene point (the one ranked first is kept) [rad].
  double dedup_angle_rad = 0.005;
  /// When both have DEPTH_OK, their rig-frame 3D points are compared
  /// instead: one point when |p_a - p_b| < max(dedup_distance_m,
  /// dedup_distance_rel x the smaller range) and their bearings are within
  /// dedup_parallax_rad (covers the parallax of camera offsets) [m], [-], [rad].
  double dedup_distance_m = 0.05;
  double dedup_distance_rel = 0.01;
  double dedup_parallax_rad = 0.1;

  /// Checks every field; the error names the key ("budget.min_quota: ...").
  Status validate() const;

  /// Reads the `budget:` section of a YAML file (a missing section = defaults)
  /// and validates it. Errors name the file and the key.
  static Result<BudgetConfig> from_yaml_file(const std::string& path);
  /// Same from YAML text; `source` names it in errors.
  static Result<BudgetConfig> from_yaml(const std::string& text, const std::string& source);
  /// Every YAML key, sorted (docs/budget.md is checked against it).
  static std::vector<std::string> keys();
};

}  // namespace omnislam::budget
