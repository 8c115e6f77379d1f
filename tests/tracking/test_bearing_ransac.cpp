// Bearing RANSAC against closed forms: the essential matrix of a known motion
// from exact bearings all around the sphere (incl. points behind the image
// plane), the angular error of a bearing turned out of its epipolar plane,
// and the issue's criterion on injected wrong matches.
#include <random>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "fusion/tracking/bearing_ransac.hpp"

namespace omnislam::tracking {
namespace {

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d s;
  s << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return s;
}

struct Scene {
  std::vector<Eigen::Vector3d> prev, cur;
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
};

// Points in every direction (half of them behind the image plane, z < 0) at
// 2..10 m; p_cur = R p_prev + t.
Scene make_scene(int n, const Eigen::Matrix3d& R, const Eigen::Vector3d& t, double noise_rad,
                 std::mt19937& rng) {
  Scene s{{}, {}, R, t};
  std::uniform_real_distribution<double> u(-1, 1), depth(2, 10);
  std::normal_distribution<double> g(0, noise_rad);
  auto jitter = [&](const Eigen::Vector3d& f) {
    if (noise_rad <= 0) return f;
    return Eigen::Vector3d((f + Eigen::Vector3d(g(rng), g(rng), g(rng))).normalized());
  };
  while (static_cast<int>(s.prev.size()) < n) {
    Eigen::Vector3d d(u(rng), u(rng), u(rng));
    if (d.norm() < 0.1 || d.norm() > 1) continue;
    const Eigen::Vector3d p = d.normalized() * depth(rng);
    s.prev.push_back(jitter(p.normalized()));
    s.cur.push_back(jitter((R * p + t).normalized()));
  }
  return s;
}

Eigen::Matrix3d rotation(double angle_rad, Eigen::Vector3d axis) {
  return Eigen::AngleAxisd(angle_rad, axis.normalized()).toRotationMatrix();
}

double sign_free_distance(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  const Eigen::Matrix3d an = a / a.norm(), bn = b / b.norm();
  return std::min((an - bn).norm(), (an + bn).norm());
}

TEST(BearingRansac, EightPointRecoversTheEssentialMatrixOfAKnownMotion) {
  std::mt19937 rng(1);
  const Eigen::Matrix3d R = rotation(0.3, {0.2, 1.0, -0.1});
  const Eigen::Vector3d t(0.4, -0.1, 0.25);
  const Scene s = make_scene(200, R, t, 0.0, rng);
  int behind = 0;
  for (const auto& f : s.prev) behind += f.z() < 0;
  ASSERT_GT(behind, 50);  // the scene really covers more than a hemisphere
  const Eigen::Matrix3d E_true = skew(t) * R;
  EXPECT_LT(sign_free_distance(essential_from_bearings(s.prev, s.cur), E_true), 1e-9);
  // The minimal 8-point case too.
  EXPECT_LT(sign_free_distance(essential_from_bearings(s.prev, s.cur, {0, 10, 20, 30, 40, 50, 60, 70}),
                               E_true),
            1e-7);
  // Every exact pair is on its epipolar plane.
  for (std::size_t k = 0; k < s.prev.size(); ++k)
    EXPECT_LT(epipolar_angle(E_true / E_true.norm(), s.prev[k], s.cur[k]), 1e-12);
}

TEST(BearingRansac, EpipolarAngleIsTheDihedralAngleForASidewaysMotion) {
  // R = I, t along x: every epipolar plane contains the x axis. Turning the
  // current bearing about x by delta moves it delta away from the plane in
  // dihedral angle; its angle to the plane is asin(rho sin(delta)), rho the
  // bearing's distance from the x axis (and the same for the previous
  // bearing against the turned plane).
  const Eigen::Matrix3d E = skew(Eigen::Vector3d::UnitX());
  const Eigen::Vector3d p(1.0, 2.0, -3.0);  // behind the image plane
  const Eigen::Vector3d fp = p.normalized();
  const Eigen::Vector3d fc = (p + Eigen::Vector3d(0.5, 0, 0)).normalized();
  for (double delta : {1e-4, 1e-3, 0.01, 0.1}) {
    const Eigen::Vector3d fc2 = rotation(delta, Eigen::Vector3d::UnitX()) * fc;
    const double rho = std::max(std::hypot(fp.y(), fp.z()), std::hypot(fc2.y(), fc2.z()));
    EXPECT_NEAR(epipolar_angle(E, fp, fc2), std::asin(rho * std::sin(delta)), 1e-12) << delta;
  }
}

struct Outcome {
  int outliers = 0, outliers_removed = 0, inliers = 0, inliers_lost = 0;
};

Outcome run_trials(const Eigen::Matrix3d& R, const Eigen::Vector3d& t, double noise_rad, int trials) {
  Outcome o;
  for (int trial = 0; trial < trials; ++trial) {
    std::mt19937 rng(100 + trial);
    Scene s = make_scene(400, R, t, noise_rad, rng);
    // 20 % wrong matches: the bearing of another point, or the right one
    // displaced by 2..20 deg in a random direction.
    std::vector<int> is_outlier(s.prev.size(), 0);
    std::uniform_int_distribution<int> pick(0, static_cast<int>(s.prev.size()) - 1);
    std::uniform_real_distribution<double> ang(2 * M_PI / 180, 20 * M_PI / 180), u(-1, 1);
    const std::vector<Eigen::Vector3d> cur_orig = s.cur;
    for (std::size_t k = 0; k < s.prev.size(); ++k) {
      if (k % 5 != 0) continue;
      is_outlier[k] = 1;
      if (k % 10 == 0) {
        int j;
        do j = pick(rng); while (j == static_cast<int>(k));
        s.cur[k] = cur_orig[j];
      } else {
        s.cur[k] = rotation(ang(rng), {u(rng), u(rng), u(rng)}) * s.cur[k];
      }
    }
    BearingRansacOptions opt;
    opt.threshold_rad = 0.003;
    opt.seed = 7 + trial;
    const BearingRansacResult r = ransac_essential(s.prev, s.cur, opt);
    EXPECT_TRUE(r.ran);
    for (std::size_t k = 0; k < s.prev.size(); ++k) {
      if (is_outlier[k]) {
        ++o.outliers;
        o.outliers_removed += r.inlier[k] == 0;
      } else {
        ++o.inliers;
        o.inliers_lost += r.inlier[k] == 0;
      }
    }
  }
  return o;
}

void expect_issue_criterion(const Outcome& o) {
  ASSERT_GT(o.outliers, 0);
  EXPECT_GE(o.outliers_removed, 0.95 * o.outliers) << o.outliers_removed << "/" << o.outliers;
  EXPECT_LE(o.inliers_lost, 0.02 * o.inliers) << o.inliers_lost << "/" << o.inliers;
}

// Noise 0.0007 rad per component (~0.5 px at 700 px/rad), threshold 0.003 rad.
TEST(BearingRansac, RemovesInjectedOutliersWideBaseline) {
  expect_issue_criterion(run_trials(rotation(0.2, {0, 1, 0.3}), {0.5, 0.1, 0.2}, 0.0007, 10));
}

TEST(BearingRansac, RemovesInjectedOutliersFrameToFrameMotion) {
  // 5 cm and 1 deg between frames: little parallax at 2..10 m.
  expect_issue_criterion(run_trials(rotation(0.017, {0.3, 1, 0}), {0.05, 0.0, 0.01}, 0.0007, 10));
}

TEST(BearingRansac, PureRotationKeepsTheInliers) {
  // No translation: E = [t]x R holds for any t; the inliers must all stay.
  expect_issue_criterion(run_trials(rotation(0.05, {1, 0.2, 0}), Eigen::Vector3d::Zero(), 0.0007, 5));
}

TEST(BearingRansac, TooFewPairsKeepsEverything) {
  std::mt19937 rng(3);
  const Scene s = make_scene(10, Eigen::Matrix3d::Identity(), {1, 0, 0}, 0.0, rng);
  BearingRansacOptions opt;
  opt.min_points = 15;
  const auto r = ransac_essential(s.prev, s.cur, opt);
  EXPECT_FALSE(r.ran);
  EXPECT_EQ(r.num_inliers, 10);
  EXPECT_EQ(std::count(r.inlier.begin(), r.inlier.end(), 1), 10);
}

}  // namespace
}  // namespace omnislam::tracking
