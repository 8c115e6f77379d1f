// The per-camera feature tracker: FAST corners bucketed on a grid, tracked
// with pyramidal Lucas-Kanade (forward-backward check), outliers rejected by
// RANSAC on bearing vectors, ORB descriptors for new features, and a quota
// chosen by score and spread. One instance per camera, one thread; the same
// images give the same features and ids (the RANSAC sampler is seeded).
//
// This header uses cv::Mat (images); include it only where images are handled
// (the tracker service, tests, benchmarks). The results are plain types
// (features.hpp).
#pragma once

#include <cstdint>
#include <optional>
#include <unordered_map>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>

#include "common/camera/camera.hpp"
#include "common/core/result.hpp"
#include "fusion/tracking/anchor.hpp"
#include "fusion/tracking/features.hpp"
#include "fusion/tracking/tracker_config.hpp"

namespace omnislam::tracking {

/// Pixels where features may live: inside the image minus
/// config.border_margin_px, inside the camera's valid circle minus
/// config.circle_margin_px, within the camera's maximum angle (the pixel
/// unprojects), and non-zero in `user_mask` when given. CV_8UC1, 255 = usable.
Result<cv::Mat> make_valid_mask(const Camera& camera, const TrackerConfig& config,
                                const cv::Mat& user_mask = cv::Mat());

class Tracker {
 public:
  /// Validates the camera, the config and the mask (config.mask_file is read
  /// when `user_mask` is empty). Builds the camera's unprojection table.
  static Result<Tracker> create(Camera camera, int camera_index, TrackerConfig config,
                                cv::Mat user_mask = cv::Mat());

  /// Tracks the live features into `gray` (CV_8UC1, the camera's size),
  /// rejects outliers, tops up empty cells, and returns at most `quota`
  /// features (config.default_quota when not given). A bad image (see
  /// check_image) returns an error and leaves the state as it was, so the
  /// next good image is tracked from the last good one.
  Result<TrackerFrame> process(const cv::Mat& gray, TimeNs stamp_ns,
                               std::optional<std::uint32_t> quota = std::nullopt);

  /// Type and size against the calibration; "black" / "saturated" when more
  /// than kBadPixelFraction of the valid pixels are <= kBlackLevel or >=
  /// kSaturatedLevel.
  Status check_image(const cv::Mat& gray) const;
  static constexpr int kBlackLevel = 8;
  static constexpr int kSaturatedLevel = 247;
  static constexpr double kBadPixelFraction = 0.98;

  void set_timing_clock(TimingClock clock) { clock_ = clock; }

  /// Forgets every track (the next image starts afresh; ids keep counting).
  void reset();

  const Camera& camera() const { return camera_; }
  int camera_index() const { return camera_index_; }
  const TrackerConfig& config() const { return config_; }
  const cv::Mat& valid_mask() const { return mask_; }
  /// Every live feature after the last frame (before the quota), by id.
  const std::vector<Feature>& live_features() const { return live_; }

 private:
  Tracker() = default;
  /// flow_scale: the flow prior's factor for this frame (flow_gap_scale).
  void track(const std::vector<cv::Mat>& prev_pyr, const std::vector<cv::Mat>& pyr, float flow_scale,
             TrackerFrame* out, std::vector<Feature>* kept);
  /// The flow prior over a frame gap: the last displacements cover the
  /// previous frame interval; a frame after a longer or shorter one (a frame
  /// skipped at the input, dropped on the way) scales them by the ratio of
  /// the intervals; after more than 3 intervals (an outage) the frame is
  /// tracked from scratch (returns 0). Advances the interval bookkeeping.
  float flow_gap_scale(TimeNs stamp_ns);
  /// Predicted displacement of every live feature into the next frame
  /// (config_.flow_prior), times `scale`; false when nothing was tracked
  /// into the last frame or `scale` is 0.
  bool predict_flow(float scale, std::vector<cv::Point2f>* prior) const;
  /// The previous pyramid to track from into `pyr`: prev_pyramid_, after
  /// replacing it by the pyramid of the previous image times the fitted gain
  /// when that gain is applied (prev_pyramid_ is not used after tracking).
  const std::vector<cv::Mat>& photometric_reference(const std::vector<cv::Mat>& pyr, TrackerFrame* out);
  /// Tops up the cells (the emptiest first under config_.max_live_features).
  void detect(const cv::Mat& image, std::vector<Feature>* live, TrackerFrame* out, std::vector<int>* new_indices);
  /// The grid cell (column, row) of the pixel nearest to (u, v), clamped to the grid.
  cv::Point cell_of(float u, float v) const;
  /// The KLT pyramid of `gray` (with derivatives) into `pyr`, reusing its buffers.
  void build_pyramid(const cv::Mat& gray, std::vector<cv::Mat>* pyr) const;
  void describe(const cv::Mat& image, std::vector<Feature>* live, const std::vector<int>& which);
  /// config_.anchor_refinement: aligns the anchor of feature `id` to `image`
  /// from KLT's `position` and moves `position` there, or re-anchors the
  /// feature at KLT's position.
  void refine_against_anchor(const cv::Mat& image, std::uint64_t id, cv::Point2f* position, TrackerCounts* counts);
  /// Anchors for the new features of `live`; forgets those of lost tracks.
  void update_anchors(const cv::Mat& image, const std::vector<Feature>& live);

  Camera camera_;
  int camera_index_ = 0;
  TrackerConfig config_;
  cv::Mat mask_;
  int grid_cols_ = 0, grid_rows_ = 0;
  std::vector<std::uint8_t> cell_usable_;  ///< grid cell has any usable pixel
  std::vector<int> cell_count_after_scan_;  ///< features in the cell after its last FAST search (-1 = never)
  std::vector<int> cell_scan_age_;          ///< frames since that search
  cv::Ptr<cv::ORB> orb_;
  std::vector<cv::Mat> prev_pyramid_;
  bool have_previous_ = false;  ///< prev_pyramid_ holds the previous frame (else only warmed buffers)
  std::vector<cv::Mat> pyramid_;  ///< this frame's; swapped with prev_pyramid_ so buffers are reused
  cv::Mat compensated_;  ///< scratch: previous image mapped to this one's brightness (its pyramid: prev_pyramid_)
  std::vector<Feature> live_;
  std::unordered_map<std::uint64_t, AnchorPatch> anchors_;  ///< by feature id (config_.anchor_refinement)
  std::uint64_t next_id_ = 0;
  /// The last frame's stamp and the interval before it (flow_gap_scale).
  TimeNs prev_stamp_ns_ = 0, prev_interval_ns_ = 0;
  TimingClock clock_ = TimingClock::Wall;
  cv::Mat occupancy_;  ///< scratch: 255 where a feature already sits (min_distance_px)
};

}  // namespace omnislam::tracking
