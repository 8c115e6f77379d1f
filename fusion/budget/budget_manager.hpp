// The feature-budget manager: per frame, chooses at most B features over all
// cameras of a rig (one merged set over the sphere, de-duplicated across
// cameras) and the per-camera quotas the trackers should obey next frame.
// Pure C++ (no DDS, no message types); deterministic: the same calls give
// the same results. docs/budget.md describes the policy.
//
//   auto m = BudgetManager::create(config, {T_rig_cam0, T_rig_cam1, ...});
//   m->add_feedback(fb);                       // optimiser's verdict on the last frame
//   Selection s = m->select(frame);            // frame[c]: what camera c offers
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Geometry>

#include "common/core/result.hpp"
#include "fusion/budget/budget_config.hpp"
#include "fusion/budget/budget_types.hpp"
#include "fusion/budget/sphere_grid.hpp"

namespace omnislam::budget {

class BudgetManager {
 public:
  /// Validates the config and the cameras (1..kMaxCameras, finite poses).
  static Result<BudgetManager> create(const BudgetConfig& config, const std::vector<Eigen::Isometry3d>& T_rig_cam);

  /// A new set of cameras (added or lost at run time): the state (share,
  /// inlier ratio) of camera indices that remain is kept; new cameras start
  /// with the mean share of the kept ones; shares are renormalised.
  Status set_cameras(const std::vector<Eigen::Isometry3d>& T_rig_cam);
  int num_cameras() const { return static_cast<int>(cameras_.size()); }
  const BudgetConfig& config() const { return config_; }

  /// The optimiser's verdict on the last frame: per-camera inlier ratios
  /// (smoothed; from feedback.cameras, or counted from the ids by their
  /// camera bits when that is empty) and the ids of inliers and outliers
  /// (used by the next select()). Cameras not in the rig are ignored.
  void add_feedback(const Feedback& feedback);

  /// One frame: frame[c] is camera c's offer (frame.size() must equal
  /// num_cameras(); missing cameras are !present). Candidate bearings must be
  /// finite unit vectors (the caller drops others).
  Selection select(const std::vector<CameraCandidates>& frame);

  /// The smoothed share of every camera (sums to 1).
  std::vector<double> shares() const;
  /// The recent inlier ratio of every camera (1 before any feedback).
  std::vector<double> inlier_ratios() const;

 private:
  struct CameraState {
    Eigen::Matrix3f R_rig_cam = Eigen::Matrix3f::Identity();
    Eigen::Vector3f t_rig_cam = Eigen::Vector3f::Zero();
    double share = 0;
    double inlier_ratio = 1.0;
    bool has_feedback = false;
    int blind_count = 0;  ///< frames in a row without a weight
  };
  struct Item {
    Eigen::Vector3f b_rig;  ///< R_rig_cam bearing_cam
    Eigen::Vector3f p_rig;  ///< rig-frame point when depth_ok
    float utility;
    float range;
    int cell;
    int camera;
    int index;
    std::uint32_t round;
    bool depth_ok;
  };

  BudgetManager(const BudgetConfig& config);
  float utility(const Candidate& c) const;
  bool duplicate(const Item& a, const Item& b) const;

  BudgetConfig config_;
  SphereGrid grid_;
  BearingIndex index_;        ///< taken items, neighbourhood dedup_angle_rad
  BearingIndex depth_index_;  ///< taken items with depth, neighbourhood dedup_parallax_rad
  float chord2_angle_, chord2_parallax_;  ///< squared chords of the de-duplication angles
  std::vector<CameraState> cameras_;
  std::vector<std::uint64_t> inlier_ids_, outlier_ids_;  ///< sorted, from the last feedback
  // Scratch (reused between frames).
  std::vector<Item> items_;
  struct Key {
    std::uint32_t utility_desc;  ///< larger utility first
    std::uint32_t item;          ///< then camera, then candidate index (items are in that order)
    bool operator<(const Key& o) const { return utility_desc != o.utility_desc ? utility_desc < o.utility_desc : item < o.item; }
  };
  std::vector<Key> keys_;
  std::vector<int> bucket_start_, round_start_, fill_;
  std::vector<std::uint32_t> cell_mask_, cell_seen_;
  std::vector<std::uint8_t> state_;  ///< per item: 0 open, 1 taken, 2 duplicate
};

/// Splits `total` into integer parts proportional to `weights` (>= 0) on top
/// of a floor of `floor_each` per part: largest remainder, ties to the lower
/// index. Sum = total when total >= floor_each x size (else every part gets
/// total / size and the rest goes to the first parts).
std::vector<std::uint32_t> apportion(std::uint32_t total, const std::vector<double>& weights, std::uint32_t floor_each);

}  // namespace omnislam::budget
