// Plain value types of the feature-budget manager (no DDS, no message types):
// what a camera offers in one frame, what the optimiser said about the last
// one, and what the manager chose.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace omnislam::budget {

/// Most cameras in a rig (BudgetQuota carries at most 32 quotas).
inline constexpr int kMaxCameras = 32;

/// One feature of one camera, as the tracker and depth registration gave it.
struct Candidate {
  std::uint64_t id = 0;                                     ///< Feature.id (upper 8 bits: camera index)
  Eigen::Vector3f bearing_cam = Eigen::Vector3f::UnitZ();   ///< unit vector in the camera frame
  std::uint32_t age = 0;                                    ///< frames tracked
  float score = 0;                                          ///< FAST score
  bool depth_ok = false;                                    ///< LiDAR range valid (DEPTH_OK)
  float range_m = 0;                                        ///< along bearing_cam [m], when depth_ok
};

/// Everything one rig camera offers in one frame.
struct CameraCandidates {
  bool present = false;            ///< a FeatureSet of this camera is in the frame
  std::uint32_t num_live = 0;      ///< live features of the tracker before its quota (FeatureSet.num_candidates)
  std::vector<Candidate> candidates;
};

/// The optimiser's verdict on one camera of the last frame.
struct CameraFeedback {
  int camera = 0;
  std::uint32_t inliers = 0;
  std::uint32_t outliers = 0;
};

/// The optimiser's verdict on one frame.
struct Feedback {
  std::vector<std::uint64_t> inlier_ids;
  std::vector<std::uint64_t> outlier_ids;
  std::vector<CameraFeedback> cameras;
};

/// One camera's part of a frame's decision.
struct CameraAllocation {
  std::uint32_t quota = 0;     ///< features the tracker should publish next frame
  float weight = 0;            ///< the camera's (smoothed) share of the budget, 0..1
  std::uint32_t target = 0;    ///< features it was allotted in this frame's selection
  std::uint32_t selected = 0;  ///< features of it selected in this frame
  std::uint32_t duplicates = 0;  ///< its candidates dropped as another camera's scene point
};

/// A selected feature: candidate `index` of camera `camera`.
struct Pick {
  int camera = 0;
  int index = 0;
  bool operator==(const Pick&) const = default;
};

struct Selection {
  std::vector<Pick> picks;                 ///< sorted by camera, then candidate id
  std::vector<CameraAllocation> cameras;   ///< one per rig camera
  std::uint32_t total_budget = 0;          ///< B (0 = no limit)
  std::uint64_t duplicates_removed = 0;
};

}  // namespace omnislam::budget
