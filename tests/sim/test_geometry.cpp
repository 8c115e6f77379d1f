// Rendered geometry against independent references: every sampled pixel's
// range-map point lies on a world surface (signed distance to the
// primitives), is the first surface along the pixel's ray (brute-force ray
// cast over every primitive), and projects back to its own pixel through the
// camera model (<= 0.01 px). Run for every preset (every camera model).
#include <cmath>
#include <random>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "fusion/sim/presets.hpp"
#include "fusion/sim/sequence.hpp"
#include "reference_geometry.hpp"

namespace omnislam::sim {
namespace {

class PresetGeometry : public ::testing::TestWithParam<std::string> {};

TEST_P(PresetGeometry, RangeMapPointsLieOnSurfacesAndProjectBack) {
  auto rig = make_preset(GetParam(), 0.2);
  ASSERT_TRUE(rig) << rig.message();
  SequenceOptions o;
  o.rig = *rig;
  o.duration_s = 2.0;
  o.seed = 3;
  auto seq = Sequence::create(o);
  ASSERT_TRUE(seq) << seq.message();
  const Frame f = seq->frame(7, /*with_range=*/true);
  ASSERT_EQ(f.images.size(), rig->rig.cameras.size());

  std::mt19937 rng(11);
  for (std::size_t c = 0; c < f.images.size(); ++c) {
    const Camera& cam = rig->rig.cameras[c].camera;
    const FloatImage& range = f.ranges[c];
    ASSERT_EQ(range.width, cam.width());
    ASSERT_EQ(range.height, cam.height());
    const Eigen::Isometry3d& T_world_cam = f.T_world_cam[c];
    // The frame's camera pose is the trajectory pose times the extrinsics.
    EXPECT_TRUE(T_world_cam.isApprox(seq->trajectory().T_world_rig(f.stamp_ns) *
                                     rig->rig.cameras[c].T_rig_cam));
    int surface = 0, sky = 0, invalid = 0;
    double max_reproj = 0.0;
    for (int s = 0; s < 400; ++s) {
      const int u = std::uniform_int_distribution<int>(0, cam.width() - 1)(rng);
      const int v = std::uniform_int_distribution<int>(0, cam.height() - 1)(rng);
      Eigen::Vector3d bearing;
      const bool valid = cam.unproject(Eigen::Vector2d(u, v), &bearing);
      const float r = range.at(u, v);
      if (!valid) {
        EXPECT_TRUE(std::isnan(r));
        EXPECT_EQ(f.images[c].at(u, v), 0) << "invalid pixel not black at " << u << "," << v;
        ++invalid;
        continue;
      }
      const Eigen::Vector3d o_world = T_world_cam.translation();
      const Eigen::Vector3d d_world = T_world_cam.linear() * bearing;
      const double ref = testing::brute_force_range(seq->world(), o_world, d_world);
      if (std::isnan(r)) {  // sky: nothing within the render range
        EXPECT_GT(ref, o.render.max_range_m * 0.999) << "cam " << c << " px " << u << "," << v;
        ++sky;
        continue;
      }
      ++surface;
      const Eigen::Vector3d p_cam = static_cast<double>(r) * bearing;
      const Eigen::Vector3d p_world = T_world_cam * p_cam;
      const double tol = 1e-5 + 2e-7 * r;  // float range map
      EXPECT_LT(testing::distance_to_surfaces(seq->world(), p_world), tol)
          << "cam " << c << " px " << u << "," << v << " range " << r;
      EXPECT_NEAR(r, ref, tol) << "cam " << c << " px " << u << "," << v;
      // World::raycast agrees too.
      Hit hit;
      ASSERT_TRUE(seq->world().raycast(o_world, d_world.normalized(), &hit, 1e4));
      EXPECT_NEAR(hit.range, ref, 1e-7 * (1 + ref));
      EXPECT_LT((hit.p_world - p_world).norm(), tol);
      Eigen::Vector2d uv;
      ASSERT_TRUE(cam.project(p_cam, &uv)) << "cam " << c << " px " << u << "," << v;
      max_reproj = std::max(max_reproj, (uv - Eigen::Vector2d(u, v)).norm());
    }
    EXPECT_LT(max_reproj, 0.01) << "camera " << c;
    EXPECT_GT(surface, 100) << "camera " << c << " sees too little of the world";
    RecordProperty("cam" + std::to_string(c), fmt::format("surface {} sky {} invalid {}", surface, sky, invalid));
  }
}

INSTANTIATE_TEST_SUITE_P(AllPresets, PresetGeometry,
                         ::testing::Values("ladybug5", "theta_dual", "stereo_pinhole", "nuscenes6"));

TEST(WorldRaycast, AgreesWithBruteForceOnRandomRays) {
  WorldOptions wo;
  wo.seed = 5;
  auto world = World::generate(wo);
  ASSERT_TRUE(world) << world.message();
  ASSERT_GT(world->boxes().size(), 20u);
  ASSERT_GT(world->cylinders().size(), 3u);
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> U(-1, 1);
  int hits = 0;
  for (int k = 0; k < 20000; ++k) {
    const Eigen::Vector3d o(60 * U(rng), 10 * U(rng), 0.5 + 2.5 * (U(rng) + 1));
    const Eigen::Vector3d d = Eigen::Vector3d(U(rng), U(rng), 0.6 * U(rng)).normalized();
    const double ref = testing::brute_force_range(*world, o, d);
    // Skip origins inside an object (World reports no hit there by design).
    if (testing::distance_to_surfaces(*world, o) < 1e-6) continue;
    bool inside = false;
    for (const Box& b : world->boxes()) {
      const Eigen::Matrix3d R = Eigen::AngleAxisd(b.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      const Eigen::Vector3d l = R.transpose() * (o - b.center);
      if ((l.cwiseAbs() - b.half).maxCoeff() < 0) inside = true;
    }
    for (const Cylinder& c : world->cylinders()) {
      if (std::hypot(o.x() - c.center.x(), o.y() - c.center.y()) < c.radius && o.z() < c.z1) inside = true;
    }
    if (inside) continue;
    Hit hit;
    const bool h = world->raycast(o, d, &hit, 200.0);
    if (ref <= 200.0) {
      ASSERT_TRUE(h) << "ray " << k << " ref " << ref;
      ASSERT_NEAR(hit.range, ref, 1e-7 * (1 + ref)) << "ray " << k;
      EXPECT_NEAR(hit.normal_world.norm(), 1.0, 1e-9);
      EXPECT_LE(hit.normal_world.dot(d), 1e-12);  // faces the ray
      EXPECT_GE(hit.albedo, 0.0);
      EXPECT_LE(hit.albedo, 1.0);
      EXPECT_FALSE(hit.sky);
      ++hits;
    } else {
      EXPECT_FALSE(h) << "ray " << k;
      EXPECT_TRUE(hit.sky);
      EXPECT_EQ(hit.object_id, -1);
    }
  }
  EXPECT_GT(hits, 10000);
}

TEST(WorldGenerate, SameSeedSameWorldAndRoadKeptClear) {
  auto traj = Trajectory::make_loop(300.0, 7.0);
  ASSERT_TRUE(traj);
  WorldOptions wo;
  wo.seed = 9;
  wo.road_xy = traj->path_xy(1.0);
  auto a = World::generate(wo), b = World::generate(wo);
  ASSERT_TRUE(a && b);
  ASSERT_EQ(a->boxes().size(), b->boxes().size());
  for (std::size_t i = 0; i < a->boxes().size(); ++i) {
    EXPECT_EQ(a->boxes()[i].center, b->boxes()[i].center);
  }
  wo.seed = 10;
  auto c = World::generate(wo);
  ASSERT_TRUE(c);
  EXPECT_FALSE(a->boxes().size() == c->boxes().size() &&
               a->boxes()[0].center == c->boxes()[0].center);
  // No object within the road clearance of the path: a vertical ray cast down
  // from every path point at rig height hits the ground at range = height,
  // and horizontal rays across the road see nothing closer than the clearance.
  for (double s = 0; s < traj->duration_s(); s += 0.5) {
    const Eigen::Isometry3d T = traj->T_world_rig(traj->start_ns() + s_to_ns(s));
    Hit hit;
    ASSERT_TRUE(a->raycast(T.translation(), -Eigen::Vector3d::UnitZ(), &hit, 100));
    EXPECT_EQ(hit.object_id, 0);
    EXPECT_NEAR(hit.range, T.translation().z(), 1e-9);
    const Eigen::Vector3d left = T.linear() * Eigen::Vector3d::UnitY();
    for (double sgn : {-1.0, 1.0}) {
      const Eigen::Vector3d d = Eigen::Vector3d(sgn * left.x(), sgn * left.y(), 0).normalized();
      if (a->raycast(T.translation(), d, &hit, 100)) {
        EXPECT_GT(hit.range, wo.road_half_width_m - 0.3) << "at t = " << s << " s";
      }
    }
  }
}

TEST(WorldOptions, InvalidValuesNameTheKey) {
  WorldOptions wo;
  wo.road_half_width_m = -1;
  EXPECT_NE(World::generate(wo).message().find("world.road_half_width_m"), std::string::npos);
  wo = {};
  wo.car_density = -2;
  EXPECT_NE(World::generate(wo).message().find("world.car_density"), std::string::npos);
}

}  // namespace
}  // namespace omnislam::sim
