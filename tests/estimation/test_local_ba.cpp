// Local bundle adjustment against the ground truth: perturbed keyframes and
// points return to the truth; the gauge keyframe does not move.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "fusion/estimation/local_ba.hpp"
#include "synthetic.hpp"

namespace omnislam::estimation {
namespace {

constexpr double kDeg = M_PI / 180.0;

struct BaScene {
  RigExtrinsics T_rig_cam;
  std::vector<Eigen::Isometry3d> T_true;
  std::vector<Eigen::Vector3d> p_true;
  std::vector<BaObservation> obs;
};

BaScene make_ba_scene(int num_keyframes, int num_points, double range_fraction, std::mt19937_64& rng) {
  BaScene s;
  const Rig rig = test::ladybug_rig();
  s.T_rig_cam = test::extrinsics(rig);
  for (int k = 0; k < num_keyframes; ++k) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = Eigen::Vector3d(0.5 * k, 0.1 * std::sin(k), 0.0);
    T.linear() = so3_exp(Eigen::Vector3d(0.0, 0.0, 0.05 * k));
    s.T_true.push_back(T);
  }
  s.p_true = test::random_points(rng, num_points, Eigen::Vector3d(0.25 * num_keyframes, 0, 0), 3.0, 15.0);
  std::normal_distribution<double> nr(0.0, 0.03);
  for (int k = 0; k < num_keyframes; ++k)
    for (std::size_t i = 0; i < s.p_true.size(); ++i)
      for (std::size_t c = 0; c < rig.cameras.size(); ++c) {
        Eigen::Vector3d b;
        if (!test::visible(rig, c, s.T_true[k], s.p_true[i], &b)) continue;
        BaObservation o;
        o.keyframe = k;
        o.point = i;
        o.camera_index = static_cast<std::uint32_t>(c);
        o.bearing_cam = test::add_bearing_noise(b, 1e-3, rng);
        if (i < range_fraction * s.p_true.size()) {
          o.range_m = (s.p_true[i] - (s.T_true[k] * s.T_rig_cam[c]).translation()).norm() + nr(rng);
          o.range_sigma_m = 0.03;
        }
        s.obs.push_back(o);
      }
  return s;
}

TEST(LocalBa, PerturbedKeyframesAndPointsReturnToTheTruth) {
  std::mt19937_64 rng(1);
  const BaScene s = make_ba_scene(10, 300, 0.3, rng);
  std::vector<BaKeyframe> kfs;
  for (std::size_t k = 0; k < s.T_true.size(); ++k)
    kfs.push_back({k == 0 ? s.T_true[k] : test::perturb(s.T_true[k], 1.0 * kDeg, 0.1, rng), k == 0});
  std::vector<BaPoint> pts;
  std::normal_distribution<double> n(0.0, 0.1);
  for (const auto& p : s.p_true) pts.push_back({p + Eigen::Vector3d(n(rng), n(rng), n(rng)), false});
  auto before = [&]() {
    double e = 0;
    for (std::size_t k = 0; k < kfs.size(); ++k) e = std::max(e, translation_error_m(kfs[k].T_world_rig, s.T_true[k]));
    return e;
  };
  const double err_before = before();
  const auto r = local_bundle_adjust(&kfs, &pts, s.obs, s.T_rig_cam);
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_LT(r->final_cost, r->initial_cost);
  double max_t = 0, max_r = 0;
  for (std::size_t k = 0; k < kfs.size(); ++k) {
    max_t = std::max(max_t, translation_error_m(kfs[k].T_world_rig, s.T_true[k]));
    max_r = std::max(max_r, rotation_error_rad(kfs[k].T_world_rig, s.T_true[k]));
  }
  std::vector<double> pe;
  for (std::size_t i = 0; i < pts.size(); ++i) pe.push_back((pts[i].p_world - s.p_true[i]).norm());
  std::sort(pe.begin(), pe.end());
  std::printf("local BA, 10 keyframes, %zu obs: max keyframe error %.4f m (before %.3f m), %.4f deg; median point error %.4f m; %d iterations\n",
              s.obs.size(), max_t, err_before, max_r / kDeg, pe[pe.size() / 2], r->iterations);
  EXPECT_LT(max_t, 0.01);
  EXPECT_LT(max_r, 0.05 * kDeg);
  EXPECT_LT(pe[pe.size() / 2], 0.02);
  // The gauge did not move.
  EXPECT_LT(translation_error_m(kfs[0].T_world_rig, s.T_true[0]), 1e-12);
}

TEST(LocalBa, BadInputIsNamed) {
  std::mt19937_64 rng(2);
  BaScene s = make_ba_scene(3, 50, 0.3, rng);
  std::vector<BaKeyframe> kfs(3);
  std::vector<BaPoint> pts(50);
  s.obs[2].point = 99;
  EXPECT_NE(local_bundle_adjust(&kfs, &pts, s.obs, s.T_rig_cam).message().find("observations[2].point"),
            std::string::npos);
  s.obs[2].point = 0;
  s.obs[3].range_m = 2.0;
  s.obs[3].range_sigma_m = 0.0;
  EXPECT_NE(local_bundle_adjust(&kfs, &pts, s.obs, s.T_rig_cam).message().find("observations[3].range_m"),
            std::string::npos);
  LocalBaOptions o;
  o.max_iterations = 0;
  EXPECT_NE(o.validate().message().find("local_ba.max_iterations"), std::string::npos);
}

}  // namespace
}  // namespace omnislam::estimation
