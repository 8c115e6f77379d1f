// Online refinement of the cameras' rotations in the rig (issue 17 item 2).
//
// A calibration off by 0.15 deg per camera costs the 240 m real-sensor loop
// three times its ATE (0.035 -> 0.103 m), while the cameras' 5 mm
// translation errors and the LiDAR's error cost nothing measurable
// (docs/estimation.md, "Calibration error"). So this refines only the
// rotations: R_rig_cam[c] = Exp(eps_c) R_rig_cam_file[c], eps_c in the rig
// frame, with the calibration file as the prior.
//
// Information comes from every tracked frame's inlier observations of map
// points, against the point *as it was made* (its origin: the camera that
// made it, that camera's centre and the rig's rotation then, its position and
// that camera's eps then): a rotation of the origin camera turns the point
// about the origin centre, a rotation of the observing camera turns its
// bearing. Both paths are in each observation's Jacobian, so a camera's own
// re-observations carry information only through parallax (they agree with
// any rotation of that camera for far points), and an observation by another
// camera (a point re-found there) carries eps_B - eps_A directly. The rig
// pose of the frame is marginalised per frame (Schur complement of its 6x6
// block), so a rotation the pose absorbs gives no information. A common
// rotation of all cameras is the rig's own orientation: it is held at the
// calibration's mean (gauge prior).
//
// The normal equations are accumulated over the whole run (the extrinsics
// are constant), in absolute form about each frame's linearisation point, so
// applying a correction does not invalidate what was gathered. A camera's
// correction is applied once its information's weakest direction has a
// sigma below max_sigma_rad (the observability check); a correction beyond
// max_correction_rad is not applied (reported). Pure C++ on Eigen.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "common/core/result.hpp"
#include "fusion/estimation/bearing_observation.hpp"

namespace omnislam::estimation {

struct ExtrinsicsRefinementOptions {
  /// Refine the cameras' rotations online (off: the calibration file's).
  bool enabled = false;
  /// The calibration file's rotation uncertainty per axis and camera (the
  /// prior) [rad], > 0.
  double prior_sigma_rad = 0.005;
  /// The mean of the cameras' corrections is held at zero with this sigma
  /// [rad] (the gauge: a common rotation is the rig's), > 0.
  double gauge_sigma_rad = 1e-5;
  /// A camera's correction is applied once the sigma of its least observed
  /// direction (data alone, other cameras and the poses marginalised) is
  /// below this [rad], > 0.
  double max_sigma_rad = 1e-3;
  /// Frames of information before any correction is applied, >= 1.
  int min_frames = 30;
  /// Huber threshold of an observation, in bearing sigmas, > 0.
  double huber_sigmas = 2.0;
  /// A correction larger than this (any camera) is not applied: the
  /// calibration file is then far off or the data misleading [rad], > 0.
  double max_correction_rad = 0.02;

  Status validate() const;  ///< names the bad key ("extrinsics_refinement.<key>: ...")
};

/// Where a map point came from (see the file comment); kept with the point
/// (OdometryMapPoint::origin).
struct PointOrigin {
  std::uint32_t camera = 0;                                   ///< the camera that made the point (A)
  Eigen::Vector3d p_world = Eigen::Vector3d::Zero();          ///< the point as made [m]
  Eigen::Vector3d c_world = Eigen::Vector3d::Zero();          ///< A's centre then [m]
  Eigen::Matrix3d R_world_rig = Eigen::Matrix3d::Identity();  ///< the rig's rotation then
  Eigen::Vector3d eps = Eigen::Vector3d::Zero();              ///< A's correction then [rad]
  /// 1-sigma of the point along its origin ray (the LiDAR range's) [m]: a
  /// residual that a range error explains weighs less.
  double range_sigma_m = 0.0;
};

/// One inlier observation of a map point with its origin.
struct RefinementObservation {
  std::uint32_t camera_index = 0;                          ///< observing camera (B)
  Eigen::Vector3d bearing_cam = Eigen::Vector3d::UnitZ();  ///< unit, in B
  PointOrigin origin;
};

class ExtrinsicsRefiner {
 public:
  ExtrinsicsRefiner() = default;
  /// T_rig_cam_file: the calibration (the prior); options validated by the caller.
  ExtrinsicsRefiner(const RigExtrinsics& T_rig_cam_file, const ExtrinsicsRefinementOptions& options,
                    double bearing_sigma_rad);

  bool enabled() const { return options_.enabled && !file_.empty(); }
  /// One tracked frame (T_world_rig its solved pose): accumulates its
  /// information with the pose marginalised. Frames with fewer than 10
  /// observations are skipped.
  void add_frame(const std::vector<RefinementObservation>& obs, const Eigen::Isometry3d& T_world_rig);
  /// Solves with the prior and the gauge; the cameras that pass the
  /// observability check take their correction. true when any correction
  /// changed (then T_rig_cam() has new rotations).
  bool update();

  /// The current extrinsics: the file's translations, rotations Exp(eps) R_file.
  const RigExtrinsics& T_rig_cam() const { return current_; }
  /// eps_c [rad] (rig frame), as applied.
  Eigen::Vector3d correction(std::size_t camera) const { return eps_.segment<3>(3 * camera); }
  /// sigma of camera c's least observed direction from the data [rad] (inf before any).
  double sigma_rad(std::size_t camera) const;
  bool applied(std::size_t camera) const { return applied_[camera] != 0; }
  std::int64_t frames() const { return frames_; }
  /// Why the last update() applied nothing (empty when it did, or before one).
  const std::string& note() const { return note_; }
  /// One line for a log: per camera the applied correction (angle and
  /// rig-frame axis components, in degrees) and its sigma, or "not
  /// observed"; with the frame count.
  std::string summary() const;

 private:
  ExtrinsicsRefinementOptions options_;
  double sigma_ = 1e-3;
  RigExtrinsics file_, current_;
  Eigen::VectorXd eps_;       // 3 per camera, applied
  Eigen::MatrixXd info_;      // accumulated, pose marginalised
  Eigen::VectorXd rhs_;
  std::vector<std::uint8_t> applied_;
  std::int64_t frames_ = 0;
  std::string note_;
};

}  // namespace omnislam::estimation
