// common/geometry: the essential matrix on bearings, its decomposition and
// the cheirality choice against a known relative pose.
#include <random>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "common/geometry/bearing_ransac.hpp"

namespace omnislam::geometry {
namespace {

TEST(RelativePose, RecoversRotationAndTranslationDirectionWithOutliers) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> n(0.0, 5e-4);
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(0.3, Eigen::Vector3d(0.2, 1.0, -0.1).normalized())).toRotationMatrix();
  const Eigen::Vector3d t = Eigen::Vector3d(0.8, -0.3, 0.5);
  std::vector<Eigen::Vector3d> fp, fc;
  for (int k = 0; k < 300; ++k) {
    // Points all around (a panoramic rig): any direction, 2..20 m.
    Eigen::Vector3d d(u(rng), u(rng), u(rng));
    const Eigen::Vector3d p_prev = d.normalized() * (2.0 + 9.0 * (u(rng) + 1.0));
    const Eigen::Vector3d p_cur = R * p_prev + t;
    Eigen::Vector3d b_cur = (p_cur.normalized() + Eigen::Vector3d(n(rng), n(rng), n(rng))).normalized();
    if (k % 5 == 0) b_cur = Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();  // 20 % outliers
    fp.push_back((p_prev.normalized() + Eigen::Vector3d(n(rng), n(rng), n(rng))).normalized());
    fc.push_back(b_cur);
  }
  BearingRansacOptions o;
  o.threshold_rad = 3e-3;
  const BearingRansacResult r = ransac_essential(fp, fc, o);
  ASSERT_TRUE(r.ran);
  EXPECT_GT(r.num_inliers, 220);
  const RelativePose pose = relative_pose_from_essential(r.E_cur_prev, fp, fc, r.inlier);
  const double rot_err = Eigen::AngleAxisd(pose.R_cur_prev * R.transpose()).angle();
  const double dir_err = std::acos(std::clamp(pose.t_cur_prev.dot(t.normalized()), -1.0, 1.0));
  EXPECT_LT(rot_err, 2e-3);
  EXPECT_LT(dir_err, 1e-2);
  EXPECT_NEAR(pose.t_cur_prev.norm(), 1.0, 1e-9);
  EXPECT_GT(pose.num_in_front, r.num_inliers * 9 / 10);
  // The four decompositions: exactly one is the truth.
  int matches = 0;
  for (const RelativePose& c : decompose_essential(r.E_cur_prev))
    matches += Eigen::AngleAxisd(c.R_cur_prev * R.transpose()).angle() < 1e-2 && c.t_cur_prev.dot(t.normalized()) > 0.99;
  EXPECT_EQ(matches, 1);
  // Depths along the rays of a noise-free pair.
  const Eigen::Vector3d P(1.0, 2.0, 6.0);
  RelativePose truth;
  truth.R_cur_prev = R;
  truth.t_cur_prev = t;
  double sp = 0, sc = 0;
  ASSERT_TRUE(ray_depths(truth, P.normalized(), (R * P + t).normalized(), &sp, &sc));
  EXPECT_NEAR(sp, P.norm(), 1e-9);
  EXPECT_NEAR(sc, (R * P + t).norm(), 1e-9);
}

}  // namespace
}  // namespace omnislam::geometry
