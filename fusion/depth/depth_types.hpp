// Plain value types of depth registration (no DDS): a LiDAR scan, a
// feature's depth and the reason when there is none.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "common/core/time.hpp"

namespace omnislam::depth {

/// One sweep of the LiDAR, in the LiDAR frame.
struct LidarScan {
  TimeNs stamp_ns = 0;              ///< reference time of the sweep (start) [ns]
  std::uint64_t seq = 0;            ///< per-sensor scan counter
  std::vector<Eigen::Vector3f> p_lidar;  ///< [m]; NaN/inf/(0,0,0) are dropped on add
  std::vector<std::int32_t> time_offset_ns;  ///< per point, relative to stamp_ns, or empty
  std::vector<std::uint16_t> ring;           ///< beam index per point, or empty
};

/// Same values and meanings as msg::DepthStatus (idl/omnislam/features.idl).
enum class DepthStatus : std::uint8_t {
  kOk = 0,          ///< depth and sigma are valid
  kNoReturn,        ///< no LiDAR points near the bearing (sky, outside the LiDAR's view)
  kTooSparse,       ///< too few points in the ray's range layer (or all on one beam line)
  kPoorFit,         ///< plane fit residual too large (or the hit lies outside the support)
  kGrazing,         ///< the ray is nearly parallel to the plane
  kSpread,          ///< range spread of the ray's layer too large
  kOutOfRange,      ///< intersection behind the camera, nearer than min_range_m or beyond max_range_m
  kStaleScan,       ///< no scan close enough in time
  kInvalidInput,    ///< the feature itself is invalid (non-finite or non-unit bearing)
  kOcclusionEdge,   ///< points of two range layers next to the ray: which one it meets is a guess
};
inline constexpr int kNumDepthStatus = 10;
const char* to_string(DepthStatus s);

struct FeatureDepth {
  float range_m = 0;   ///< along bearing_cam from the camera centre [m] (not z-depth); 0 unless kOk
  float sigma_m = 0;   ///< 1-sigma of range_m [m]; 0 unless kOk
  DepthStatus status = DepthStatus::kNoReturn;
  std::uint16_t support = 0;  ///< LiDAR points used for the fit (plane inliers)
};

/// Depths for the features of one camera frame.
struct FrameDepth {
  TimeNs scan_stamp_ns = 0;  ///< stamp of the scan used (0 when none)
  std::uint64_t scan_seq = 0;
  double radius_rad = 0;     ///< neighbourhood radius used
  /// The scan's points were moved to the exposure time with the pose history
  /// (de-skew and time alignment). false: no pose history covering the sweep
  /// and the exposure (none received yet, or farther than
  /// max_extrapolation_ns from the known poses), so the points are used as
  /// the LiDAR measured them, each at its own time.
  bool motion_compensated = false;
  std::vector<FeatureDepth> depths;  ///< one per input bearing, same order
};

/// Split of the work (steady-clock time), accumulated [s].
struct DepthTiming {
  double deskew_s = 0;     ///< scan -> rig frame at the exposure (motion compensation)
  double transform_s = 0;  ///< rig -> camera, field-of-view selection, bearings
  double index_s = 0;      ///< building the angular index
  double query_s = 0;      ///< neighbour search, range layers, edge test
  double fit_s = 0;        ///< plane fits, intersection, sigma
};

}  // namespace omnislam::depth
