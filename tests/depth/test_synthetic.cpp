// Depth registration on closed-form geometry: planes, a pole in front of a
// wall, the sky, grazing rays, sparse beams; pinhole and a 220 deg fisheye.
// The reference is the exact ray cast of the same scene from the camera.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>

#include "common/camera/camera_model.hpp"
#include "fusion/depth/depth_registrar.hpp"
#include "tests/depth/depth_test_util.hpp"
#include "tests/depth/synthetic_scene.hpp"

namespace omnislam::depth {
namespace {

using testing::FeatureGrid;
using testing::Scene;
using testing::SpinningLidar;

constexpr TimeNs kStamp = 1'700'000'000'000'000'000;

Camera pinhole(int w = 640, int h = 480, double f = 400) {
  auto m = make_camera_model("pinhole-radtan", {f, f, (w - 1) / 2.0, (h - 1) / 2.0, 0, 0, 0, 0});
  EXPECT_TRUE(m.ok()) << m.message();
  return Camera(*m, w, h);
}

/// Equidistant fisheye with a 220 deg field of view in an 800 x 800 image.
Camera fisheye220() {
  const double half = 110.0 * M_PI / 180.0;
  const double f = 380.0 / half;
  auto m = make_camera_model("kannala-brandt", {f, f, 399.5, 399.5, 0, 0, 0, 0});
  EXPECT_TRUE(m.ok()) << m.message();
  ValidArea a;
  a.max_angle_rad = half;
  a.circle_cx = 399.5;
  a.circle_cy = 399.5;
  a.circle_radius = 380;
  return Camera(*m, 800, 800, a);
}

testing::PoseAt at_rest(const Eigen::Isometry3d& T = Eigen::Isometry3d::Identity()) {
  return [T](TimeNs) { return T; };
}

/// The defaults, with the plane residual limit of a noise-free LiDAR.
DepthConfig noise_free() {
  DepthConfig c;
  c.max_plane_rms_m = 0.005;
  c.max_plane_rms_rel = 0;
  return c;
}

std::unique_ptr<DepthRegistrar> make(const Rig& rig, DepthConfig c = noise_free()) {
  auto r = DepthRegistrar::create(c, rig);
  EXPECT_TRUE(r.ok()) << r.message();
  return std::move(*r);
}

/// Exact range along each bearing from the camera (rig = world at rest).
std::vector<std::optional<double>> truth(const Scene& scene, const Eigen::Isometry3d& T_world_cam,
                                         const std::vector<Eigen::Vector3f>& bearings) {
  std::vector<std::optional<double>> out;
  for (const auto& b : bearings)
    out.push_back(scene.raycast(T_world_cam.translation(), (T_world_cam.linear() * b.cast<double>()).normalized()));
  return out;
}

double elevation_rad(const Eigen::Isometry3d& T_world_cam, const Eigen::Vector3f& b) {
  const Eigen::Vector3d d = T_world_cam.linear() * b.cast<double>();
  return std::asin(std::clamp(d.z() / d.norm(), -1.0, 1.0));
}

std::map<DepthStatus, int> histogram(const FrameDepth& f) {
  std::map<DepthStatus, int> h;
  for (const auto& d : f.depths) ++h[d.status];
  return h;
}

std::string describe(const FrameDepth& f) {
  std::string s;
  for (const auto& [k, v] : histogram(f)) s += std::string(to_string(k)) + "=" + std::to_string(v) + " ";
  return s;
}

TEST(DepthSynthetic, BeamSpacingIsMeasuredFromRings) {
  Scene scene = testing::box_room(20, 20, -3, 10);
  SpinningLidar l;
  const LidarScan scan = testing::simulate_scan(scene, l, at_rest(), kStamp);
  const double expected = (l.el_max - l.el_min) / (l.rings - 1);
  EXPECT_NEAR(estimate_beam_spacing_rad(scan), expected, 0.02 * expected);
  LidarScan no_rings = scan;
  no_rings.ring.clear();
  EXPECT_EQ(estimate_beam_spacing_rad(no_rings), 0.0);
}

TEST(DepthSynthetic, PlaneAtKnownDistancePinhole) {
  Scene scene;
  scene.planes.push_back({Eigen::Vector3d::UnitX(), 8.0});  // wall x = 8
  const Eigen::Isometry3d T_rig_cam = testing::looking(0.1, 0.05, {0.2, -0.1, 0.15});
  const Camera cam = pinhole();
  auto reg = make(testing::make_rig({{cam, T_rig_cam}}));
  SpinningLidar l;
  auto rep = reg->add_scan(testing::simulate_scan(scene, l, at_rest(), kStamp));
  ASSERT_TRUE(rep.ok()) << rep.message();
  const FeatureGrid g = testing::feature_grid(cam, 16);
  auto res = reg->register_features(0, kStamp + 50'000'000, g.bearing_cam);
  ASSERT_TRUE(res.ok()) << res.message();
  const auto ref = truth(scene, T_rig_cam, g.bearing_cam);
  int inside_band = 0, ok_inside = 0;
  for (std::size_t i = 0; i < g.bearing_cam.size(); ++i) {
    const auto& d = res->depths[i];
    const double el = elevation_rad(T_rig_cam, g.bearing_cam[i]);
    if (d.status == DepthStatus::kOk) {
      ASSERT_TRUE(ref[i]);
      EXPECT_NEAR(d.range_m, *ref[i], 0.005 * *ref[i]) << "feature " << i;
      EXPECT_GT(d.sigma_m, 0);
      EXPECT_GE(d.support, reg->config().min_support);
    } else {
      EXPECT_EQ(d.range_m, 0);  // no invented depth
    }
    // Well inside the LiDAR's vertical field of view (camera 0.15 m above it).
    if (el > l.el_min + 0.05 && el < l.el_max - 0.05) {
      ++inside_band;
      ok_inside += d.status == DepthStatus::kOk;
    }
    if (el > l.el_max + 0.06) {
      EXPECT_EQ(d.status, DepthStatus::kNoReturn) << "feature " << i;
    }
  }
  ASSERT_GT(inside_band, 100);
  EXPECT_GE(ok_inside, 0.95 * inside_band) << describe(*res);
}

TEST(DepthSynthetic, FisheyeBeyond180DegreesInARoom) {
  Scene scene = testing::box_room(6, 4, -1.5, 2.5);
  const Eigen::Isometry3d T_rig_cam = testing::looking(0.3, 0.0, {0.1, 0.05, 0.1});
  const Camera cam = fisheye220();
  auto reg = make(testing::make_rig({{cam, T_rig_cam}}));
  SpinningLidar l;
  l.rings = 64;
  l.el_min = -1.0;
  l.el_max = 1.0;
  l.azimuths = 2000;
  ASSERT_TRUE(reg->add_scan(testing::simulate_scan(scene, l, at_rest(), kStamp)).ok());
  const FeatureGrid g = testing::feature_grid(cam, 20);
  auto res = reg->register_features(0, kStamp, g.bearing_cam);
  ASSERT_TRUE(res.ok()) << res.message();
  const auto ref = truth(scene, T_rig_cam, g.bearing_cam);
  int beyond90 = 0, ok_beyond90 = 0, band = 0, ok_band = 0;
  std::vector<double> rel_errors;
  for (std::size_t i = 0; i < g.bearing_cam.size(); ++i) {
    const auto& d = res->depths[i];
    const double el = elevation_rad(T_rig_cam, g.bearing_cam[i]);
    const bool in_band = el > l.el_min + 0.05 && el < l.el_max - 0.05;
    if (d.status == DepthStatus::kOk) {
      ASSERT_TRUE(ref[i]);
      rel_errors.push_back(std::abs(d.range_m - *ref[i]) / *ref[i]);
      // Two beams on the two walls of a corner look like one plane (the
      // chord); such features are rare and never far off.
      EXPECT_NEAR(d.range_m, *ref[i], 0.05 * *ref[i]) << "feature " << i << " at " << g.uv[i].transpose();
    }
    if (!in_band) continue;
    ++band;
    ok_band += d.status == DepthStatus::kOk;
    if (g.bearing_cam[i].z() < -0.05f) {  // more than 93 deg off the axis
      ++beyond90;
      ok_beyond90 += d.status == DepthStatus::kOk;
    }
  }
  ASSERT_GT(rel_errors.size(), 200u);
  std::sort(rel_errors.begin(), rel_errors.end());
  EXPECT_LT(rel_errors[rel_errors.size() / 2], 0.002);
  EXPECT_LT(rel_errors[rel_errors.size() * 95 / 100], 0.01);
  ASSERT_GT(beyond90, 20);
  // Corners of the room (two walls in one neighbourhood) are rejected, the rest measured.
  EXPECT_GE(ok_beyond90, 0.7 * beyond90) << describe(*res);
  EXPECT_GE(ok_band, 0.75 * band) << describe(*res);
}

/// Pole (radius 0.25 m at 8 m) in front of a wall at 12 m; the camera 0.2 m
/// below the LiDAR. Bearings across the pole and beside it, at a few
/// heights; f = azimuth / the pole's angular half-width (|f| < 1: the ray
/// meets the pole).
struct PoleRun {
  std::vector<double> f;
  std::vector<std::optional<double>> ref;
  FrameDepth res;
};

PoleRun run_pole(const DepthConfig& config) {
  Scene scene;
  scene.planes.push_back({Eigen::Vector3d::UnitX(), 12.0});
  scene.cylinders.push_back({Eigen::Vector2d(8.0, 0.0), 0.25, -3.0, 4.0});
  const Eigen::Isometry3d T_rig_cam = testing::looking(0.0, 0.0, {0.0, 0.0, -0.2});
  const Camera cam = pinhole(640, 480, 500);
  auto reg = make(testing::make_rig({{cam, T_rig_cam}}), config);
  SpinningLidar l;
  EXPECT_TRUE(reg->add_scan(testing::simulate_scan(scene, l, at_rest(), kStamp)).ok());
  std::vector<Eigen::Vector3f> bearings;
  PoleRun run;
  const double half_width = std::asin(0.25 / 8.0);
  for (double el : {-0.2, -0.1, 0.0, 0.1})
    for (double f = -3.0; f <= 3.0; f += 0.1) {
      const double az = f * half_width;
      const Eigen::Vector3d d_world(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
      bearings.push_back((T_rig_cam.linear().transpose() * d_world).cast<float>());
      run.f.push_back(f);
    }
  auto res = reg->register_features(0, kStamp, bearings);
  EXPECT_TRUE(res.ok());
  run.res = *res;
  run.ref = truth(scene, T_rig_cam, bearings);
  return run;
}

TEST(DepthSynthetic, PoleInFrontOfWallTakesTheSurfaceTheRayMeets) {
  const PoleRun run = run_pole(DepthConfig{});
  int on_pole = 0, ok_on_pole = 0, on_wall = 0, ok_on_wall = 0, beside = 0, ok_beside = 0;
  for (std::size_t i = 0; i < run.f.size(); ++i) {
    const auto& d = run.res.depths[i];
    ASSERT_TRUE(run.ref[i]);
    const double ref = *run.ref[i];
    const bool pole = ref < 10.0;
    const double af = std::abs(run.f[i]);
    if (pole && af < 0.5) {  // the central half of the pole
      ++on_pole;
      ok_on_pole += d.status == DepthStatus::kOk;
    } else if (af > 2.2) {  // well clear of the pole
      ++on_wall;
      ok_on_wall += d.status == DepthStatus::kOk;
    } else if (!pole && af > 1.3) {  // beside the pole, within the neighbourhood radius of it
      ++beside;
      ok_beside += d.status == DepthStatus::kOk;
    }
    // Every depth given is the one of the surface the ray meets: never the
    // wall's for a ray on the pole (near its silhouette the ray grazes the
    // round surface: GRAZING is right there), never the pole's for a ray
    // beside it (the gross error of the foreground rule this replaced) -
    // except within one LiDAR column (3.5 mrad = 0.11 f) of the silhouette,
    // where the scan cannot tell which side the ray is on.
    const bool silhouette = af > 0.89 && af < 1.12;
    if (d.status == DepthStatus::kOk && !silhouette) {
      EXPECT_NEAR(d.range_m, ref, (pole ? 0.03 : 0.01) * ref) << "f " << run.f[i] << (pole ? " (pole)" : " (wall)");
    }
    // Edges only where two surfaces are next to the ray.
    if (d.status == DepthStatus::kOcclusionEdge) {
      EXPECT_GT(af, 0.5) << "f " << run.f[i];
      EXPECT_LT(af, 2.2) << "f " << run.f[i];
    }
  }
  ASSERT_GT(on_pole, 10);
  ASSERT_GT(beside, 10);
  EXPECT_GE(ok_on_pole, 0.9 * on_pole) << describe(run.res);
  EXPECT_GE(ok_on_wall, 0.8 * on_wall) << describe(run.res);
  // Beside the pole the wall is measured (the foreground rule gave none of
  // these the wall's depth).
  EXPECT_GE(ok_beside, 0.5 * beside) << describe(run.res);
}

TEST(DepthSynthetic, WithoutTheParallaxTestTheCameraSeesThePoleWhereTheLidarSawTheWall) {
  // The same scene with edge_parallax off: rays on the pole near its
  // silhouette get the wall's depth (the LiDAR, 0.2 m higher, saw the wall
  // there), which is why the test is on by default.
  DepthConfig config;
  config.edge_parallax = false;
  const PoleRun run = run_pole(config);
  int wrong = 0;
  for (std::size_t i = 0; i < run.f.size(); ++i) {
    const auto& d = run.res.depths[i];
    if (d.status == DepthStatus::kOk && *run.ref[i] < 10.0 && std::abs(d.range_m - *run.ref[i]) > 0.1 * *run.ref[i])
      ++wrong;
  }
  EXPECT_GT(wrong, 0) << describe(run.res);
}

TEST(DepthSynthetic, SkyHasNoReturn) {
  Scene scene;
  scene.planes.push_back({Eigen::Vector3d::UnitZ(), -1.8});  // ground only
  const Eigen::Isometry3d T_rig_cam = testing::looking(0.0, 0.35);
  const Camera cam = pinhole();
  auto reg = make(testing::make_rig({{cam, T_rig_cam}}));
  SpinningLidar l;
  ASSERT_TRUE(reg->add_scan(testing::simulate_scan(scene, l, at_rest(), kStamp)).ok());
  const FeatureGrid g = testing::feature_grid(cam, 16);
  auto res = reg->register_features(0, kStamp, g.bearing_cam);
  ASSERT_TRUE(res.ok());
  const auto ref = truth(scene, T_rig_cam, g.bearing_cam);
  int sky = 0;
  for (std::size_t i = 0; i < g.bearing_cam.size(); ++i) {
    if (ref[i]) continue;
    ++sky;
    EXPECT_EQ(res->depths[i].status, DepthStatus::kNoReturn) << "feature " << i;
    EXPECT_EQ(res->depths[i].range_m, 0);
  }
  EXPECT_GT(sky, 100);
}

TEST(DepthSynthetic, GrazingRaysAreRejected) {
  // A wall whose normal is 70 deg from the optical axis; limit 60 deg.
  const double tilt = 70.0 * M_PI / 180.0;
  Scene scene;
  const Eigen::Vector3d n(std::cos(tilt), std::sin(tilt), 0);
  scene.planes.push_back({n, 3.0});
  const Eigen::Isometry3d T_rig_cam = testing::looking(0.0, 0.0);
  const Camera cam = pinhole(640, 480, 800);
  DepthConfig c = noise_free();
  c.max_incidence_rad = 60.0 * M_PI / 180.0;
  auto reg = make(testing::make_rig({{cam, T_rig_cam}}), c);
  SpinningLidar l;
  l.azimuths = 3600;
  ASSERT_TRUE(reg->add_scan(testing::simulate_scan(scene, l, at_rest(), kStamp)).ok());
  const FeatureGrid g = testing::feature_grid(cam, 16);
  auto res = reg->register_features(0, kStamp, g.bearing_cam);
  ASSERT_TRUE(res.ok());
  int steep = 0, grazing = 0;
  for (std::size_t i = 0; i < g.bearing_cam.size(); ++i) {
    const Eigen::Vector3d d = T_rig_cam.linear() * g.bearing_cam[i].cast<double>();
    const double incidence = std::acos(std::abs(n.dot(d.normalized())));
    const auto s = res->depths[i].status;
    if (incidence > 64.0 * M_PI / 180.0) {
      EXPECT_NE(s, DepthStatus::kOk) << "incidence " << incidence;
      if (s == DepthStatus::kNoReturn) continue;
      ++steep;
      grazing += s == DepthStatus::kGrazing;
    }
  }
  ASSERT_GT(steep, 50);
  EXPECT_GE(grazing, 0.8 * steep) << describe(*res);
}

TEST(DepthSynthetic, SparseBeamsGiveTooSparseNotDepth) {
  Scene scene;
  scene.planes.push_back({Eigen::Vector3d::UnitX(), 8.0});
  const Eigen::Isometry3d T_rig_cam = testing::looking(0.0, 0.0);
  const Camera cam = pinhole();
  auto reg = make(testing::make_rig({{cam, T_rig_cam}}));
  SpinningLidar l;
  l.rings = 4;  // 13 deg apart: never two beams in one neighbourhood
  l.el_min = -0.4;
  l.el_max = 0.3;
  ASSERT_TRUE(reg->add_scan(testing::simulate_scan(scene, l, at_rest(), kStamp)).ok());
  const FeatureGrid g = testing::feature_grid(cam, 8);
  auto res = reg->register_features(0, kStamp, g.bearing_cam);
  ASSERT_TRUE(res.ok());
  const auto h = histogram(*res);
  EXPECT_EQ(h.count(DepthStatus::kOk), 0u) << describe(*res);
  EXPECT_GT(h.count(DepthStatus::kTooSparse) ? h.at(DepthStatus::kTooSparse) : 0, 50) << describe(*res);
}

TEST(DepthSynthetic, SigmaMatchesTheObservedError) {
  // Range noise 3 cm on a wall at 10 m, tilted 30 deg: the normalised errors
  // err / sigma over many features and scans must have an RMS near 1.
  const double tilt = 30.0 * M_PI / 180.0;
  Scene scene;
  scene.planes.push_back({Eigen::Vector3d(std::cos(tilt), std::sin(tilt), 0), 10.0});
  const Eigen::Isometry3d T_rig_cam = testing::looking(0.0, 0.0);
  const Camera cam = pinhole();
  DepthConfig c;
  c.range_noise_floor_m = 0.0;
  c.bearing_sigma_rad = 0.0;
  c.max_plane_rms_m = 0.2;
  double sum_z2 = 0;
  int n = 0;
  for (unsigned seed = 1; seed <= 8; ++seed) {
    auto reg = make(testing::make_rig({{cam, T_rig_cam}}), c);
    SpinningLidar l;
    l.range_noise_m = 0.03;
    ASSERT_TRUE(reg->add_scan(testing::simulate_scan(scene, l, at_rest(), kStamp, seed, seed)).ok());
    const FeatureGrid g = testing::feature_grid(cam, 24);
    auto res = reg->register_features(0, kStamp, g.bearing_cam);
    ASSERT_TRUE(res.ok());
    const auto ref = truth(scene, T_rig_cam, g.bearing_cam);
    for (std::size_t i = 0; i < g.bearing_cam.size(); ++i) {
      const auto& d = res->depths[i];
      if (d.status != DepthStatus::kOk) continue;
      const double z = (d.range_m - *ref[i]) / d.sigma_m;
      sum_z2 += z * z;
      ++n;
    }
  }
  ASSERT_GT(n, 500);
  const double rms_z = std::sqrt(sum_z2 / n);
  EXPECT_GT(rms_z, 0.6) << "sigma too pessimistic";
  EXPECT_LT(rms_z, 1.6) << "sigma too optimistic";
}

}  // namespace
}  // namespace omnislam::depth
