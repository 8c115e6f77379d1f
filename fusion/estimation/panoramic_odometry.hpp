// PanoramicOdometry: the estimator's in-process tracking front-end.
//
// Fed one frame at a time with every camera's observations (feature id,
// camera index, bearing_cam, optional LiDAR range), it keeps a local map of
// points keyed by feature id and estimates T_world_rig per frame. process()
// is a list of named steps, each in a file of its own (docs/estimation.md,
// "Where things are"):
//   initialise   odometry_initialiser.cpp  frame 0's LiDAR ranges (world =
//                rig at frame 0), or two views on bearings (up to scale)
//   predict      motion_model.hpp          constant velocity (the one predictor)
//   associate    odometry_association.cpp  by feature id, re-finding by ORB descriptor
//   solve        odometry_solve.cpp        P3P-RANSAC when the prediction is
//                poor, pose-only optimisation, the pose guard (pose_guard.hpp)
//   recover      odometry_recovery.cpp     lost: extrapolate, re-initialise
//   map          odometry_local_map.cpp    statistics, refine, fuse, triangulate, cull
//   keyframe     odometry_keyframes.cpp    keyframe decision, local BA scheduling
//   extrinsics   odometry_local_map.cpp    online refinement of the camera
//                rotations (extrinsics_refinement.hpp; off by default)
// Its output carries what RigPose and TrackingFeedback publish.
//
// Without LiDAR: a two-view initialisation on bearings, then tracking up to
// scale (status tracking_up_to_scale, metric = false). Local BA (optional)
// runs in a worker thread, applied at the next keyframe.
#pragma once

#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include <Eigen/Geometry>

#include "common/camera/rig.hpp"
#include "common/core/result.hpp"
#include "common/core/time.hpp"
#include "fusion/estimation/bearing_observation.hpp"
#include "fusion/estimation/extrinsics_refinement.hpp"
#include "fusion/estimation/motion_model.hpp"
#include "fusion/estimation/odometry_options.hpp"
#include "fusion/estimation/odometry_types.hpp"
#include "fusion/estimation/pose_guard.hpp"

namespace omnislam::estimation {

const char* to_string(TrackingStatus status);

class PanoramicOdometry {
 public:
  /// Errors: invalid options, a rig without cameras.
  static Result<PanoramicOdometry> create(const RigExtrinsics& T_rig_cam, const OdometryOptions& options = {});
  static Result<PanoramicOdometry> create(const Rig& rig, const OdometryOptions& options = {});

  PanoramicOdometry(PanoramicOdometry&&) noexcept;
  PanoramicOdometry& operator=(PanoramicOdometry&&) noexcept;
  ~PanoramicOdometry();  ///< joins a running BA worker

  /// One frame. Errors only for a frame that cannot be used at all (stamp
  /// not after the previous frame's). The features must meet the
  /// FrameFeature preconditions (asserted, not re-checked: the node
  /// validates each message once).
  ///
  /// Without ranges the map cannot be initialised metrically: with
  /// two_view_init it initialises from two views once the parallax suffices
  /// and then tracks up to scale (status tracking_up_to_scale, metric false).
  Result<OdometryOutput> process(const OdometryFrame& frame);

  const std::unordered_map<std::uint64_t, OdometryMapPoint>& map() const { return map_; }
  bool initialised() const { return initialised_; }
  const OdometryOptions& options() const { return options_; }
  /// The accepted poses the prediction extrapolates (the last two tracked).
  const MotionModel& motion_model() const { return motion_; }
  /// The extrinsics in use: the calibration's, with the refined rotations
  /// once extrinsics_refinement has applied them.
  const RigExtrinsics& extrinsics() const { return T_rig_cam_; }
  const ExtrinsicsRefiner& extrinsics_refiner() const { return refiner_; }

 private:
  PanoramicOdometry(RigExtrinsics T_rig_cam, OdometryOptions options);

  // ---- Input (panoramic_odometry.cpp).
  /// The frame's features as the steps use them: asserts the FrameFeature
  /// preconditions (the caller validated), normalises the bearings, drops
  /// ranges beyond max_range_m (counted) and, up to scale, every range.
  std::vector<FrameFeature> prepare_features(const OdometryFrame& frame, OdometryOutput* out) const;

  // ---- Initialisation (odometry_initialiser.cpp). Both fill out.
  /// The first frame with min_init_points ranges: its ranged features become
  /// metric map points (world = rig frame now); else two_view_init.
  void initialise(const std::vector<FrameFeature>& features, TimeNs stamp, OdometryOutput* out);
  /// The no-LiDAR initialisation: reference view, then relative pose +
  /// triangulation once the parallax suffices. true when initialised.
  bool try_two_view_init(const std::vector<FrameFeature>& features, TimeNs stamp, OdometryOutput* out);
  /// Map point from a feature's LiDAR range under T_world_rig.
  void add_lidar_point(const FrameFeature& f, const Eigen::Isometry3d& T_world_rig);
  /// Starts (or extends) a triangulation track with one view (bearing only) from T_world_cam.
  void add_track_view(const FrameFeature& f, const Eigen::Isometry3d& T_world_cam);

  // ---- Association (odometry_association.cpp).
  /// One BearingObservation per feature with a map point (same order as features).
  struct Association {
    std::vector<BearingObservation> obs;
    std::vector<std::size_t> feature;  ///< index into the frame's features per observation
  };
  Association associate(const std::vector<FrameFeature>& features) const;
  /// Re-finds map points for features without an id match (descriptor,
  /// search window around the prediction); re-keys them. Returns the count.
  std::size_t refind_by_descriptor(const std::vector<FrameFeature>& features, const Eigen::Isometry3d& T_pred);

  // ---- Pose (odometry_solve.cpp).
  struct SolvedPose {
    PoseEstimate est;
    bool degraded = false;  ///< the guard could not confirm it (pose_guard.hpp)
    GuardCheck check;       ///< the guard's last check (when options.guard)
  };
  /// Prediction or RANSAC start, pose-only optimisation, then the guard
  /// (re-solve from several starts when it fires). nullopt (with
  /// out->message) when the frame cannot be tracked.
  std::optional<SolvedPose> solve_pose(const Association& assoc, const Eigen::Isometry3d& T_pred, TimeNs stamp,
                                       OdometryOutput* out);
  /// The guard on a solved pose: check, re-solve, decide (odometry_solve.cpp).
  void guard_pose(const Association& assoc, const Eigen::Isometry3d& T_pred, TimeNs stamp, SolvedPose* solved,
                  OdometryOutput* out) const;
  /// A tracked frame: leaves the lost state, fills the pose part of out
  /// (degraded: status degraded, inflated covariance).
  void accept_pose(const SolvedPose& solved, bool was_lost, OdometryOutput* out);

  /// A pose on a re-initialised map: adds the re-anchoring's covariance and
  /// publishes it degraded while that exceeds the noise gates.
  void apply_reanchor(OdometryOutput* out) const;
  /// A degraded frame: the map and the motion model stay as they were.
  void finish_degraded(const PoseEstimate& est, OdometryOutput* out);

  // ---- Recovery (odometry_recovery.cpp).
  /// A frame that could not be tracked: lost at the extrapolated pose, or a
  /// re-initialisation from its LiDAR ranges after reinit_lost_frames.
  void on_lost(const std::vector<FrameFeature>& features, TimeNs stamp, OdometryOutput* out);

  // ---- Local map (odometry_local_map.cpp).
  /// Per-camera residuals and feedback ids; with count_in_map also the
  /// points' inlier/outlier counts (not for a degraded pose).
  void update_point_statistics(const Association& assoc, const PoseEstimate& est, bool count_in_map,
                               OdometryOutput* out);
  /// The latest descriptor of every inlier observation.
  void update_descriptors(const std::vector<FrameFeature>& features, const Association& assoc,
                          const PoseEstimate& est);
  /// Triangulated points take views near their prediction and are re-fitted.
  void refine_points(const Association& assoc, const PoseEstimate& est);
  /// LiDAR points average new inlier ranges (running mean).
  void fuse_lidar_ranges(const std::vector<FrameFeature>& features, const Association& assoc,
                         const PoseEstimate& est);
  /// Features not in the map extend their tracks; new points from two views on.
  void triangulate_new_points(const std::vector<FrameFeature>& features, const Eigen::Isometry3d& T_world_rig,
                              OdometryOutput* out);
  /// Points that keep failing, points and tracks not seen lately.
  void cull(OdometryOutput* out);
  /// Records where a new map point came from (the extrinsics refinement's model).
  void set_origin(OdometryMapPoint* mp, std::uint32_t camera, const Eigen::Isometry3d& T_world_rig) const;
  /// The frame's inliers to the refiner; new rotations into T_rig_cam_.
  void refine_extrinsics(const Association& assoc, const PoseEstimate& est, OdometryOutput* out);

  // ---- Keyframes and local BA (odometry_keyframes.cpp).
  /// Keyframe when the interval, the parallax or an inlier drop says so.
  bool decide_keyframe(const Association& assoc, const PoseEstimate& est, TimeNs stamp);
  /// At a keyframe: applies the BA started at the previous one, starts the
  /// next; may correct T_world_rig (returned) and out->T_world_rig.
  Eigen::Isometry3d schedule_local_ba(const std::vector<FrameFeature>& features, const Eigen::Isometry3d& T_world_rig,
                                      TimeNs stamp, OdometryOutput* out);
  struct KeyframeRecord {
    TimeNs stamp = 0;
    Eigen::Isometry3d T_world_rig;
    std::vector<FrameFeature> features;  ///< in the map and not outliers at this keyframe
  };
  struct BaJob;  // a local BA on a copy of the window (odometry_keyframes.cpp)
  std::unique_ptr<BaJob> make_ba_job() const;
  /// Applies a finished job: window poses and points, the correction of the
  /// newest window keyframe to everything newer (poses, new points, tracks).
  bool apply_ba(BaJob& job, Eigen::Isometry3d* T_world_rig_current);

  struct Track {
    std::vector<TriangulationView> views;
    std::uint32_t camera_index = 0;
    std::int64_t last_seen_frame = 0;
  };
  struct InitReference {
    TimeNs stamp = 0;
    std::int64_t frame = 0;
    std::unordered_map<std::uint64_t, FrameFeature> features;
  };

  RigExtrinsics T_rig_cam_;
  OdometryOptions options_;
  ExtrinsicsRefiner refiner_;
  std::unordered_map<std::uint64_t, OdometryMapPoint> map_;
  std::unordered_map<std::uint64_t, Track> tracks_;
  bool initialised_ = false;
  bool metric_ = true;  // false after a two-view (up-to-scale) initialisation
  std::optional<InitReference> init_ref_;
  bool lost_ = false;
  int lost_frames_ = 0;  // consecutive
  std::int64_t frame_index_ = -1;
  std::optional<TimeNs> last_stamp_;
  MotionModel motion_;                // the last two tracked poses
  /// Set when the map was re-initialised at an extrapolated pose
  /// (odometry_recovery.cpp): that pose and its covariance, carried to every
  /// later pose on this map (apply_reanchor).
  struct Reanchor {
    Eigen::Isometry3d T_world_rig;
    Matrix6d covariance;
    double lost_s = 0.0;
  };
  std::optional<Reanchor> reanchor_;
  std::size_t last_inliers_ = 0;      // the previous tracked frame's (the guard's inlier drop; 0: none)
  // Last keyframe.
  TimeNs kf_stamp_ = 0;
  Eigen::Isometry3d kf_T_world_rig_ = Eigen::Isometry3d::Identity();
  std::size_t kf_inliers_ = 0;
  std::uint64_t map_version_ = 0;
  std::deque<KeyframeRecord> keyframes_;  // local BA window
  std::unique_ptr<BaJob> ba_job_;         // started at the last keyframe, applied at the next
};

}  // namespace omnislam::estimation
