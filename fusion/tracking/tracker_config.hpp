// Settings of the per-camera feature tracker (fusion/tracking/tracker.hpp).
// Every field is documented here once (docs/tracker.md lists them with their
// defaults); validate() names the bad key. Loadable from the `tracker:`
// section of a YAML file with the field names as keys (e.g. `tracker:
// {klt_window_px: 21}`); keys that are missing keep their defaults, unknown
// keys are errors.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/core/result.hpp"

namespace omnislam::tracking {

struct TrackerConfig {
  // --- detection (FAST on pyramid level 0, bucketed on a grid) ---
  /// Side of a square grid cell [px]. Detection tops up cells with fewer than
  /// max_per_cell live features; the quota spreads its picks over the same cells.
  int cell_size_px = 80;
  /// Most live features per grid cell.
  int max_per_cell = 4;
  /// Most live features of the camera (tracked + new) [features]; 0 = no cap
  /// (every cell fills to max_per_cell). KLT's cost is proportional to the
  /// live features, and the budget manager publishes ~100 per camera of them:
  /// a full-size 1616x1232 camera would otherwise carry ~800. Under the cap
  /// detection tops up the emptiest cells first, one corner per cell and
  /// round, so the features stay spread over the image. Keep it well above
  /// the quota and budget.full_texture_candidates (150).
  int max_live_features = 0;
  /// FAST intensity threshold [grey levels, 0..255].
  int fast_threshold = 20;
  /// FAST non-maximum suppression (3x3 on the FAST score).
  bool fast_nonmax = true;
  /// A cell that is not full is searched again when it lost a feature since
  /// its last search, or when that search is this many frames old (1 = every
  /// frame). Saves FAST on texture-poor cells that keep coming up empty.
  int rescan_frames = 5;
  /// Smallest distance between two live features [px]; new corners closer to
  /// an existing feature are discarded, and of two tracks that converge the
  /// younger one is dropped.
  double min_distance_px = 12.0;
  /// Pixels within this distance of the image border are not used [px]
  /// (covers the FAST circle, the KLT window and the ORB patch).
  int border_margin_px = 32;
  /// Pixels within this distance inside the edge of the camera's valid circle
  /// are not used [px] (the dark border of a fisheye is not a corner).
  double circle_margin_px = 8.0;
  /// Optional mask image file, PNG or JPEG (read as 8-bit grey, same size as
  /// the camera; non-zero = usable), e.g. to hide the rig's own body. "" = none.
  std::string mask_file;

  // --- tracking (pyramidal Lucas-Kanade) ---
  /// Pyramid levels above the full image (0 = full image only). Built once per
  /// frame and shared by KLT of this and the next frame.
  int pyramid_levels = 3;
  /// KLT window side [px] (odd).
  int klt_window_px = 15;
  /// KLT iterations per level.
  int klt_iterations = 10;
  /// KLT stops iterating when the update is below this [px].
  double klt_epsilon_px = 0.03;
  /// Forward-backward check: a track is dropped when tracking it back into
  /// the previous image lands farther than this from where it started [px].
  /// <= 0 disables the check.
  double fb_threshold_px = 0.5;
  /// Pyramid levels of the backward pass of the forward-backward check:
  /// -1 = a full pyramidal track back from scratch; 0 .. pyramid_levels =
  /// start the backward track at the feature's previous position (where a
  /// consistent track must land) and refine only on this many levels above
  /// the full image (cheaper: the coarse levels are skipped).
  int fb_levels = -1;
  /// Flow prior: start each track at its predicted position instead of
  /// where it was, and search only flow_prior_levels levels around it. The
  /// prediction is the feature's own displacement over the last frame
  /// (constant velocity in the image); a feature detected in the last frame
  /// takes the median displacement of the tracks in its 3x3 grid cells (else
  /// of all tracks). The backward pass of the forward-backward check starts
  /// symmetrically (the new position minus the predicted displacement) on as
  /// many levels. A track that fails this way (KLT or the check) is lost, as
  /// without a prior. The displacements cover the previous frame interval: a
  /// frame after a longer or shorter one (more than 25 % off: a frame skipped
  /// or dropped) scales them by the ratio of the intervals, and a frame more
  /// than 3 intervals after the last (an outage) is tracked from scratch.
  /// false = every track from scratch on the full pyramid (fb_levels applies).
  bool flow_prior = false;
  /// Pyramid levels above the full image searched around the prediction
  /// (0 .. pyramid_levels). Each level is ~a quarter of the forward and
  /// backward KLT cost of the full pyramid.
  int flow_prior_levels = 0;
  /// With flow_prior: the backward pass of the forward-backward check tracks
  /// from scratch on the full pyramid, as without a prior, instead of
  /// symmetrically around the prediction: only the forward pass is cheaper,
  /// and the check is as strong as without a prior (a backward track started
  /// near the right answer tends to confirm it).
  bool flow_prior_backward_from_scratch = false;

  // --- anchored refinement (fusion/tracking/anchor.hpp) ---
  /// After KLT (and the forward-backward check), align each track's first
  /// appearance (its anchor patch, sampled at detection) to the current full
  /// image with an affine warp under a gain and offset, and take that
  /// position: frame-to-frame errors then do not add up over the track's
  /// life. A track whose alignment fails a check below keeps its KLT position
  /// and is re-anchored there (its patch is sampled again from this image).
  bool anchor_refinement = true;
  /// Side of the anchor patch [px] (odd).
  int anchor_window_px = 15;
  /// Most alignment iterations per track and frame (it stops when the centre
  /// moves < anchor_epsilon_px; not converged = failed).
  int anchor_iterations = 10;
  /// The alignment has converged when an update moves the centre by less
  /// than this [px]. 0.03 (KLT's klt_epsilon_px) saves ~15 % of the
  /// alignment's cost at full size, same poses there, but the 300 m loop at
  /// x0.25 was not as good (docs/tracker.md).
  double anchor_epsilon_px = 0.01;
  /// Smallest normalised cross-correlation of the aligned patch with its
  /// anchor [-1..1].
  double anchor_min_zncc = 0.85;
  /// Largest distance between the aligned position and KLT's [px].
  double anchor_max_shift_px = 1.5;
  /// Largest scale change of the patch since its anchor (both singular
  /// values of the warp in [1/x, x]) [-], > 1.
  double anchor_max_scale = 1.5;
  /// A track whose alignment fails keeps KLT's position and its anchor for
  /// up to this many failures in a row (e.g. a patch saturated by an
  /// exposure step for a frame or two), and is re-anchored at the next one;
  /// 0 = re-anchored at the first failure [frames].
  int anchor_patience_frames = 3;

  // --- photometric compensation (auto-exposure steps; KLT assumes constant brightness) ---
  /// Before KLT, estimate the gain between the previous and the current
  /// image: the median ratio of 5x5 box means around every live feature's
  /// previous position on the coarsest pyramid level, in both images (boxes
  /// near black or saturation left out); when it differs from 1 by more than
  /// gain_compensation_min_change, KLT tracks from the previous image times
  /// that gain. Without it an exposure step of x0.6 / x1.4 loses most tracks.
  bool gain_compensation = true;
  /// Smallest relative gain change that is compensated, |gain - 1| [-].
  /// Below it the previous image is used as it is (KLT tolerates a few %).
  double gain_compensation_min_change = 0.08;

  // --- outlier rejection (RANSAC on bearing vectors) ---
  /// Largest angle between a bearing and its epipolar plane for an inlier [rad].
  double ransac_threshold_rad = 0.003;
  /// Most RANSAC iterations per frame (fewer when the confidence is reached).
  int ransac_max_iterations = 200;
  /// Probability that at least one sample was outlier-free, 0..1 (exclusive).
  double ransac_confidence = 0.999;
  /// Fewer tracked features than this: no RANSAC (all kept).
  int ransac_min_points = 15;
  /// Seed of the RANSAC sampler (the tracker is deterministic for a given seed).
  std::uint32_t ransac_seed = 42;

  // --- descriptors (ORB, 32 bytes) ---
  /// Compute ORB descriptors of new features (and of refreshed ones).
  bool orb_enabled = true;
  /// ORB patch size [px] (also its border: see border_margin_px).
  int orb_patch_size = 31;
  /// Recompute the descriptor of a tracked feature every this many frames of
  /// its age (0 = only at detection).
  int orb_refresh_frames = 0;

  // --- publishing ---
  /// Most features published per frame when no budget manager sent a quota.
  int default_quota = 400;

  /// Checks every field; the error names the key ("tracker.klt_window_px: ...").
  Status validate() const;

  /// Reads the `tracker:` section of a YAML file (a missing section = defaults)
  /// and validates it. Errors name the file and the key.
  static Result<TrackerConfig> from_yaml_file(const std::string& path);
  /// Every YAML key, sorted (docs/tracker.md is checked against it).
  static std::vector<std::string> keys();
  /// Same from YAML text; `source` names it in errors.
  static Result<TrackerConfig> from_yaml(const std::string& text, const std::string& source);
};

}  // namespace omnislam::tracking
