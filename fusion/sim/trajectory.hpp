// Smooth rig trajectories for the simulator, queryable at any time.
//
// The path is a uniform cubic B-spline in the ground plane (C2: position,
// velocity and acceleration continuous), traversed with the spline parameter
// linear in time, so the pose is an exact closed-form function of t (no
// table look-up): speed varies a little around the mean (slower in tight
// turns, like a car). Closed paths (loop, figure-eight) are periodic: a query
// past one lap wraps around. Open paths (straight) clamp at their ends.
//
// Rig frame (vehicle): x forward, y left, z up. World: z up, ground z = 0.
// T_world_rig(t) = [R_z(yaw) R_y(pitch) R_x(roll) | (x, y, height)], yaw
// along the path's tangent, roll/pitch a small smooth wobble (two sines) so
// every rotation axis is excited.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "common/core/result.hpp"
#include "common/core/time.hpp"

namespace omnislam::sim {

/// A realistic epoch (2023-11-14T22:13:20Z) so int64 ns stamps matter.
inline constexpr TimeNs kDefaultStartNs = 1'700'000'000'000'000'000LL;

struct TrajectoryOptions {
  TimeNs start_ns = kDefaultStartNs;  ///< time of the first pose
  double height_m = 1.8;              ///< rig origin above the ground
  double wobble_deg = 0.5;            ///< amplitude of the roll and pitch wobble
  /// Loop only: corner radius [m]; 0 = a quarter of the short side (the
  /// default shape). Smaller corners give sharper turn entries (yaw rate
  /// 0 -> speed / radius within the 4 m control spacing). 0 or in
  /// [2, short side / 2].
  double corner_radius_m = 0.0;
};

class Trajectory {
 public:
  /// Closed loop: a rounded 2:1 rectangle of about `length_m` (four 90-degree
  /// turns of options.corner_radius_m), driven counter-clockwise at mean
  /// `speed_mps`, starting on the middle of the bottom side heading +x.
  static Result<Trajectory> make_loop(double length_m = 300.0, double speed_mps = 7.0,
                                      const TrajectoryOptions& options = {});
  /// Straight road along +x from the origin, `length_m` long.
  static Result<Trajectory> make_straight(double length_m = 300.0, double speed_mps = 7.0,
                                          const TrajectoryOptions& options = {});
  /// Figure-eight (lemniscate of Gerono) of about `length_m`, crossing at the origin.
  static Result<Trajectory> make_figure_eight(double length_m = 300.0, double speed_mps = 7.0,
                                              const TrajectoryOptions& options = {});
  /// By name: "loop", "straight", "figure-eight" (or "figure8").
  static Result<Trajectory> make(const std::string& kind, double length_m, double speed_mps,
                                 const TrajectoryOptions& options = {});

  /// Pose of the rig in the world at time t (ns, absolute).
  Eigen::Isometry3d T_world_rig(TimeNs t) const;
  /// Linear velocity of the rig origin in the world frame, m/s.
  Eigen::Vector3d velocity_world(TimeNs t) const;
  /// Angular velocity in the rig frame, rad/s (central difference, 0.1 ms).
  Eigen::Vector3d angular_velocity_rig(TimeNs t) const;

  TimeNs start_ns() const { return start_ns_; }
  /// End of one lap (closed paths) or of the path (open ones).
  TimeNs end_ns() const;
  double duration_s() const { return num_segments_ / u_rate_; }
  bool periodic() const { return periodic_; }
  double length_m() const { return length_m_; }
  double mean_speed_mps() const { return speed_mps_; }
  const std::string& kind() const { return kind_; }
  const TrajectoryOptions& options() const { return options_; }

  /// Points along the path every ~`step_m` metres (one lap), for the world's
  /// keep-clear road.
  std::vector<Eigen::Vector2d> path_xy(double step_m = 1.0) const;

 private:
  static Result<Trajectory> from_control_points(std::string kind,
                                                std::vector<Eigen::Vector2d> control,
                                                bool periodic, double speed_mps,
                                                const TrajectoryOptions& options);
  // Position, first and second derivative wrt the spline parameter u.
  void eval(double u, Eigen::Vector2d* p, Eigen::Vector2d* dp, Eigen::Vector2d* ddp) const;
  double param(TimeNs t) const;

  std::string kind_;
  std::vector<Eigen::Vector2d> control_;
  bool periodic_ = true;
  int num_segments_ = 0;
  double u_rate_ = 1.0;  ///< spline parameter per second
  double length_m_ = 0.0;
  double speed_mps_ = 0.0;
  TimeNs start_ns_ = kDefaultStartNs;
  TrajectoryOptions options_;
};

}  // namespace omnislam::sim
