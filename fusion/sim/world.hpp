// A procedural, seeded, textured 3D world for the rig simulator.
//
// World frame: z up, ground plane z = 0 (metres). Objects: yaw-rotated boxes
// (building façades, cars, crates) and vertical cylinders (poles), spread
// over the area around a road (a list of xy points the world keeps clear, so
// a trajectory never drives through an object). Everything is textured with
// band-limited multi-octave noise plus sparse marks (discs, rotated
// rectangles) — natural-looking, never periodic — so FAST/KLT can track it.
// Rays that hit nothing within their max range see the sky (at infinity, no
// LiDAR return).
//
// Usage:
//   sim::WorldOptions wo; wo.seed = 7; wo.road_xy = trajectory.path_xy(1.0);
//   auto world = sim::World::generate(wo);           // Result<World>
//   sim::Hit hit;
//   if (world->raycast(origin_world, dir_world, &hit, 100.0)) { ... hit.range ... }
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "common/core/result.hpp"

namespace omnislam::sim {

struct WorldOptions {
  std::uint64_t seed = 1;
  /// xy points of the road (spaced ~1 m) the world is built along and keeps
  /// free of objects (e.g. Trajectory::path_xy(1.0)). Empty: a straight
  /// street along x from -60 m to 60 m.
  std::vector<Eigen::Vector2d> road_xy;
  double road_half_width_m = 4.0;  ///< clearance from the road centre line to any object
  double building_density = 1.0;  ///< multipliers of the default object counts
  double car_density = 1.0;
  double pole_density = 1.0;
  double box_density = 1.0;

  /// Names the bad key ("world.road_half_width_m: must be > 0, got -1").
  Status validate() const;
};

/// What a ray hit. `sky` rays have range = +inf, object_id = -1, albedo of the sky.
struct Hit {
  double range = 0.0;                 ///< distance along the unit direction, m
  Eigen::Vector3d p_world = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal_world = Eigen::Vector3d::UnitZ();  ///< unit, faces the ray
  double albedo = 0.0;                ///< surface reflectance in [0, 1]
  int object_id = -1;                 ///< 0 ground, >= 1 objects, -1 sky
  bool sky = true;
};

/// Yaw-rotated box resting on (or above) the ground.
struct Box {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  ///< world, m
  Eigen::Vector3d half = Eigen::Vector3d::Ones();    ///< half sizes along the box axes
  double yaw = 0.0;                                  ///< rotation about world z, rad
  int object_id = 1;
  int material = 0;  ///< 0 façade, 1 car, 2 crate
  double base_albedo = 0.5;
};

/// Vertical cylinder (pole) from z0 to z1.
struct Cylinder {
  Eigen::Vector2d center = Eigen::Vector2d::Zero();
  double radius = 0.15, z0 = 0.0, z1 = 5.0;
  int object_id = 1;
  double base_albedo = 0.5;
};

class World {
 public:
  /// Deterministic in `options` (same seed -> same world).
  static Result<World> generate(const WorldOptions& options);
  /// A world from explicit objects (tests); ids must be >= 1.
  static World from_objects(std::vector<Box> boxes, std::vector<Cylinder> cylinders,
                            std::uint64_t texture_seed = 1);

  /// Casts a ray; `dir_world` must be unit length. Returns true and fills
  /// `hit` for a surface within (0, max_range]; false (and a sky hit) when
  /// nothing is hit. `pixel_angle_rad` (angular size of the pixel the ray
  /// belongs to; 0 = none) band-limits the texture for rendering; geometry
  /// is exact either way.
  bool raycast(const Eigen::Vector3d& origin_world, const Eigen::Vector3d& dir_world, Hit* hit,
               double max_range, double pixel_angle_rad = 0.0) const;

  /// Sky brightness in [0, 1] for a unit direction (smooth, brighter higher up).
  static double sky_albedo(const Eigen::Vector3d& dir_world);

  const std::vector<Box>& boxes() const { return boxes_; }
  const std::vector<Cylinder>& cylinders() const { return cylinders_; }
  std::uint64_t texture_seed() const { return texture_seed_; }

  /// Albedo of object `object_id` at texture coordinates (u, v) [m] with
  /// pixel footprint `fp` [m] (exposed for tests of the texture).
  double albedo(int object_id, int material, double base, double u, double v, double fp) const;

 private:
  void build_grid();
  bool trace_objects(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_max,
                     double* t_hit, int* prim, int* face) const;

  std::vector<Box> boxes_;
  std::vector<Eigen::Vector2d> box_cos_sin_;  ///< (cos, sin) of each box's yaw
  std::vector<Cylinder> cylinders_;
  std::uint64_t texture_seed_ = 1;
  double z_top_ = 0.0;  ///< highest object point
  // Uniform xy grid over the objects (CSR: cell -> primitive refs; a ref
  // >= 0 is a box index, < 0 is cylinder -1 - ref).
  double grid_x0_ = 0.0, grid_y0_ = 0.0, cell_ = 4.0;
  int nx_ = 0, ny_ = 0;
  std::vector<int> cell_start_;
  std::vector<int> cell_refs_;
};

}  // namespace omnislam::sim
