// Rendering camera images of a sim::World by ray casting every pixel.
//
// Each pixel centre (u, v) (integer coordinates, OpenCV convention) is
// unprojected with the camera's exact model (Camera::unproject), the ray is
// cast from the camera centre, and the hit is shaded: albedo x (ambient +
// Lambert sun), the sky at infinity as a smooth bright gradient. Pixels
// outside the camera's valid area are 0. Optional vignetting (brightness
// 1 - strength (theta / theta_max)^2 with theta the ray's angle from the
// axis) and Gaussian noise (sigma in grey levels, seeded per
// (seed, camera, frame, pixel), so output is the same for any thread count).
//
//   sim::CameraRays rays(rig.cameras[0].camera);       // once per camera
//   sim::FloatImage range;
//   sim::GrayImage img = sim::render(world, rays, T_world_cam, options, &range);
//   // p_world = T_world_cam * (range.at(u, v) * bearing_cam(u, v))
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include <Eigen/Geometry>

#include "common/camera/camera.hpp"
#include "common/core/result.hpp"
#include "fusion/sim/image.hpp"
#include "fusion/sim/world.hpp"

namespace omnislam::sim {

struct RenderOptions {
  double noise_sigma = 0.0;           ///< grey levels (0..255 scale), Gaussian; 0 = none
  bool vignetting = false;
  double vignetting_strength = 0.35;  ///< brightness loss at the largest ray angle, [0, 1)
  double exposure = 1.0;              ///< brightness gain, (0, 4]
  double max_range_m = 1000.0;        ///< rays longer than this see the sky
  int threads = 0;                    ///< 0 = all hardware threads
  /// Noise keys: the noise of a pixel is a function of (seed, camera_index,
  /// frame_index, pixel) only.
  std::uint64_t seed = 1;
  int camera_index = 0;
  std::int64_t frame_index = 0;
  Eigen::Vector3d sun_dir_world = Eigen::Vector3d(0.4, 0.3, 0.866).normalized();

  /// Names the bad key ("render.noise_sigma: must be in [0, 50], got -1").
  Status validate() const;
};

/// Per-pixel unit bearings of a camera, computed once (exact unprojection
/// of every pixel centre), with each pixel's angular size and vignetting
/// angle. ~20 bytes per pixel.
class CameraRays {
 public:
  CameraRays() = default;
  explicit CameraRays(const Camera& camera, int threads = 0);

  int width() const { return width_; }
  int height() const { return height_; }
  /// False outside the camera's valid area (the pixel renders black).
  bool valid(int u, int v) const { return valid_[index(u, v)] != 0; }
  /// Unit bearing of pixel centre (u, v) in the camera frame.
  Eigen::Vector3d bearing_cam(int u, int v) const { return bearing_[index(u, v)].cast<double>(); }
  /// Angle between this pixel's ray and its neighbour's, rad.
  float pixel_angle(int u, int v) const { return pixel_angle_[index(u, v)]; }
  /// theta / theta_max of the pixel's ray (0 on the axis, 1 at the widest valid ray).
  float relative_angle(int u, int v) const { return rel_angle_[index(u, v)]; }

 private:
  std::size_t index(int u, int v) const { return static_cast<std::size_t>(v) * width_ + u; }
  int width_ = 0, height_ = 0;
  std::vector<Eigen::Vector3f> bearing_;
  std::vector<float> pixel_angle_;
  std::vector<float> rel_angle_;
  std::vector<std::uint8_t> valid_;
};

/// Renders one image. `range`, when given, receives the range map (metres
/// along the bearing; NaN for sky and invalid pixels).
GrayImage render(const World& world, const CameraRays& rays, const Eigen::Isometry3d& T_world_cam,
                 const RenderOptions& options, FloatImage* range = nullptr);
/// Same, building the rays on the fly (convenient for one image; cache
/// CameraRays when rendering many frames of the same camera).
GrayImage render(const World& world, const Camera& camera, const Eigen::Isometry3d& T_world_cam,
                 const RenderOptions& options, FloatImage* range = nullptr);

/// Runs fn(row) for rows [0, rows) on `threads` threads (0 = hardware).
/// Rows are handed out dynamically; fn must write only its own row.
void parallel_rows(int rows, int threads, const std::function<void(int)>& fn);

}  // namespace omnislam::sim
