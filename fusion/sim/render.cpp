#include "fusion/sim/render.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <thread>

#include <fmt/format.h>

#include "fusion/sim/procedural.hpp"

namespace omnislam::sim {

Status RenderOptions::validate() const {
  if (!(noise_sigma >= 0.0 && noise_sigma <= 50.0)) {
    return fail(fmt::format("render.noise_sigma: must be in [0, 50] grey levels, got {}", noise_sigma));
  }
  if (!(vignetting_strength >= 0.0 && vignetting_strength < 1.0)) {
    return fail(fmt::format("render.vignetting_strength: must be in [0, 1), got {}",
                            vignetting_strength));
  }
  if (!(exposure > 0.0 && exposure <= 4.0)) {
    return fail(fmt::format("render.exposure: must be in (0, 4], got {}", exposure));
  }
  if (!(max_range_m > 0.0)) {
    return fail(fmt::format("render.max_range_m: must be > 0, got {}", max_range_m));
  }
  if (threads < 0) return fail(fmt::format("render.threads: must be >= 0, got {}", threads));
  if (!(std::fabs(sun_dir_world.norm() - 1.0) < 1e-6)) {
    return fail("render.sun_dir_world: must be a unit vector");
  }
  return ok_status();
}

void parallel_rows(int rows, int threads, const std::function<void(int)>& fn) {
  int n = threads > 0 ? threads : static_cast<int>(std::thread::hardware_concurrency());
  n = std::clamp(n, 1, std::max(1, rows));
  if (n == 1) {
    for (int r = 0; r < rows; ++r) fn(r);
    return;
  }
  std::atomic<int> next{0};
  auto work = [&] {
    for (int r = next.fetch_add(1); r < rows; r = next.fetch_add(1)) fn(r);
  };
  std::vector<std::thread> pool;
  for (int k = 1; k < n; ++k) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
}

CameraRays::CameraRays(const Camera& camera, int threads)
    : width_(camera.width()), height_(camera.height()) {
  const std::size_t n = static_cast<std::size_t>(width_) * height_;
  bearing_.assign(n, Eigen::Vector3f::Zero());
  pixel_angle_.assign(n, 0.0f);
  rel_angle_.assign(n, 0.0f);
  valid_.assign(n, 0);
  std::vector<double> theta(n, 0.0);
  parallel_rows(height_, threads, [&](int v) {
    for (int u = 0; u < width_; ++u) {
      Eigen::Vector3d b;
      const std::size_t i = index(u, v);
      if (camera.unproject(Eigen::Vector2d(u, v), &b)) {
        bearing_[i] = b.cast<float>();
        valid_[i] = 1;
        theta[i] = std::atan2(b.head<2>().norm(), b.z());
      }
    }
  });
  double theta_max = 0.0;
  for (std::size_t i = 0; i < n; ++i)
    if (valid_[i]) theta_max = std::max(theta_max, theta[i]);
  auto angle = [&](std::size_t a, std::size_t b) {
    const Eigen::Vector3d x = bearing_[a].cast<double>(), y = bearing_[b].cast<double>();
    return static_cast<float>(std::atan2(x.cross(y).norm(), x.dot(y)));
  };
  parallel_rows(height_, threads, [&](int v) {
    for (int u = 0; u < width_; ++u) {
      const std::size_t i = index(u, v);
      if (!valid_[i]) continue;
      rel_angle_[i] = theta_max > 0 ? static_cast<float>(theta[i] / theta_max) : 0.0f;
      float a = 0.0f;
      int count = 0;
      if (u + 1 < width_ && valid_[index(u + 1, v)]) a += angle(i, index(u + 1, v)), ++count;
      if (u > 0 && valid_[index(u - 1, v)]) a += angle(i, index(u - 1, v)), ++count;
      if (v + 1 < height_ && valid_[index(u, v + 1)]) a += angle(i, index(u, v + 1)), ++count;
      if (v > 0 && valid_[index(u, v - 1)]) a += angle(i, index(u, v - 1)), ++count;
      pixel_angle_[i] = count ? a / count : 0.0f;
    }
  });
}

GrayImage render(const World& world, const CameraRays& rays, const Eigen::Isometry3d& T_world_cam,
                 const RenderOptions& options, FloatImage* range) {
  GrayImage img;
  img.width = rays.width();
  img.height = rays.height();
  img.pixels.assign(static_cast<std::size_t>(img.width) * img.height, 0);
  if (range) {
    range->width = img.width;
    range->height = img.height;
    range->pixels.assign(img.pixels.size(), std::numeric_limits<float>::quiet_NaN());
  }
  const Eigen::Matrix3d R = T_world_cam.linear();
  const Eigen::Vector3d origin = T_world_cam.translation();
  const std::uint64_t noise_key =
      hash_keys(options.seed, 0x6e6f697365ULL, static_cast<std::uint64_t>(options.camera_index),
                static_cast<std::uint64_t>(options.frame_index));
  parallel_rows(img.height, options.threads, [&](int v) {
    for (int u = 0; u < img.width; ++u) {
      if (!rays.valid(u, v)) continue;
      const std::size_t i = static_cast<std::size_t>(v) * img.width + u;
      const Eigen::Vector3d d = (R * rays.bearing_cam(u, v)).normalized();
      Hit hit;
      double value;
      if (world.raycast(origin, d, &hit, options.max_range_m, rays.pixel_angle(u, v))) {
        const double sun = std::max(0.0, hit.normal_world.dot(options.sun_dir_world));
        value = hit.albedo * (0.55 + 0.45 * sun);
        if (range) range->pixels[i] = static_cast<float>(hit.range);
      } else {
        value = hit.albedo;
      }
      value *= 255.0 * options.exposure;
      if (options.vignetting) {
        const double r = rays.relative_angle(u, v);
        value *= 1.0 - options.vignetting_strength * r * r;
      }
      if (options.noise_sigma > 0.0) {
        value += options.noise_sigma * to_normal_fast(hash_combine(noise_key, i));
      }
      img.pixels[i] = static_cast<std::uint8_t>(std::clamp(std::lround(value), 0L, 255L));
    }
  });
  return img;
}

GrayImage render(const World& world, const Camera& camera, const Eigen::Isometry3d& T_world_cam,
                 const RenderOptions& options, FloatImage* range) {
  return render(world, CameraRays(camera, options.threads), T_world_cam, options, range);
}

}  // namespace omnislam::sim
