// The pose guard's decisions (pose_guard.hpp) on hand-made estimates, and
// resolve_pose on a synthetic frame whose solved pose is wrong.
#include <gtest/gtest.h>

#include <random>

#include "fusion/estimation/pose_guard.hpp"
#include "synthetic.hpp"

namespace omnislam::estimation {
namespace {

PoseEstimate estimate(std::size_t inliers, const Eigen::Isometry3d& T = Eigen::Isometry3d::Identity()) {
  PoseEstimate e;
  e.T_world_rig = T;
  e.num_inliers = inliers;
  e.covariance = 1e-6 * Matrix6d::Identity();
  return e;
}

Eigen::Isometry3d moved(double x_m, double yaw_rad) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation().x() = x_m;
  T.linear() = Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return T;
}

const OdometryOptions kOptions;
constexpr double kDt6Hz = 1.0 / 6.0;

TEST(PoseGuard, AGoodPoseNearThePredictionPasses) {
  const GuardCheck g = check_pose(estimate(250, moved(0.05, 0.01)), 300, 260, Eigen::Isometry3d::Identity(), kDt6Hz,
                                  true, kOptions);
  EXPECT_FALSE(g.fired()) << g.describe();
  EXPECT_FALSE(g.doubtful());
}

TEST(PoseGuard, ATurnEntryWithinTheAngularGatePasses) {
  // Yaw rate 0 -> 0.6 rad/s within one frame at 6 Hz: 0.1 rad off the prediction.
  const GuardCheck g =
      check_pose(estimate(200, moved(0.02, 0.1)), 300, 220, Eigen::Isometry3d::Identity(), kDt6Hz, true, kOptions);
  EXPECT_FALSE(g.fired()) << g.describe();
}

TEST(PoseGuard, AnInlierCollapseFires) {
  // The frame on main: 22 of 300 inliers, the previous frame 180.
  const GuardCheck g = check_pose(estimate(22), 300, 180, Eigen::Isometry3d::Identity(), kDt6Hz, true, kOptions);
  EXPECT_TRUE(g.inlier_collapse) << g.describe();
  EXPECT_TRUE(g.doubtful());
  // A drop against the previous frame alone (ratio fine: few associations).
  const GuardCheck d = check_pose(estimate(40), 60, 200, std::nullopt, kDt6Hz, true, kOptions);
  EXPECT_TRUE(d.inlier_collapse) << d.describe();
  // No previous frame known (after a loss): the ratio alone decides.
  EXPECT_FALSE(check_pose(estimate(40), 60, 0, std::nullopt, kDt6Hz, true, kOptions).fired());
}

TEST(PoseGuard, AJumpFiresAndNeedsStrongSupport) {
  // 0.81 m off the prediction at 6 Hz (gate 0.1 + 15 / 36 = 0.52 m).
  const GuardCheck weak =
      check_pose(estimate(120, moved(0.81, 0.0)), 300, 130, Eigen::Isometry3d::Identity(), kDt6Hz, true, kOptions);
  EXPECT_TRUE(weak.jump) << weak.describe();
  EXPECT_NEAR(weak.gate_m, 0.1 + 15.0 / 36.0, 1e-12);
  EXPECT_TRUE(weak.doubtful()) << "40 % support is not enough for a jump";
  const GuardCheck strong =
      check_pose(estimate(270, moved(0.81, 0.0)), 300, 260, Eigen::Isometry3d::Identity(), kDt6Hz, true, kOptions);
  EXPECT_TRUE(strong.fired());
  EXPECT_FALSE(strong.doubtful()) << "a real jump seen by 90 % of the associations is accepted";
  // Up to scale the translation means nothing; the rotation still counts.
  EXPECT_FALSE(
      check_pose(estimate(120, moved(5.0, 0.0)), 300, 130, Eigen::Isometry3d::Identity(), kDt6Hz, false, kOptions)
          .jump);
  EXPECT_TRUE(
      check_pose(estimate(120, moved(0.0, 0.4)), 300, 130, Eigen::Isometry3d::Identity(), kDt6Hz, false, kOptions)
          .jump);
}

TEST(PoseGuard, DegradedCovarianceIsInflatedToAtLeastTheGate) {
  const GuardCheck g =
      check_pose(estimate(22, moved(0.81, 0.0)), 300, 180, Eigen::Isometry3d::Identity(), kDt6Hz, true, kOptions);
  const Matrix6d c = degraded_covariance(1e-6 * Matrix6d::Identity(), g, kOptions);
  EXPECT_GE(c(0, 0), 0.81 * 0.81);
  EXPECT_GE(c(5, 5), g.gate_rad * g.gate_rad);
  EXPECT_GE(c(1, 2), 0.0);
}

// A frame where the solved pose is wrong (0.8 m, 0.2 rad off): resolve_pose
// must find the true one from RANSAC / the prediction, by inliers over all
// associations, even when 60 % of the associations are wrong.
TEST(PoseGuard, ResolveFindsTheTruePoseAmongWrongAssociations) {
  const Rig rig = test::ladybug_rig();
  RigExtrinsics T_rig_cam;
  for (const auto& c : rig.cameras) T_rig_cam.push_back(c.T_rig_cam);
  std::mt19937_64 rng(7);
  const Eigen::Isometry3d T_true = moved(1.0, 0.3);
  std::vector<BearingObservation> obs;
  std::uniform_real_distribution<double> u(-12.0, 12.0), uz(-1.0, 4.0), u01(0.0, 1.0);
  while (obs.size() < 300) {
    const Eigen::Vector3d p(u(rng), u(rng), uz(rng));
    for (std::uint32_t c = 0; c < T_rig_cam.size(); ++c) {
      Eigen::Vector3d b;
      if (!test::visible(rig, c, T_true, p, &b)) continue;
      BearingObservation o;
      o.camera_index = c;
      o.feature_id = obs.size();
      o.p_world = p;
      std::normal_distribution<double> n01(0.0, 1.0);
      const Eigen::Vector3d wrong(n01(rng), n01(rng), n01(rng));
      o.bearing_cam = u01(rng) < 0.6 ? wrong.normalized() : test::add_bearing_noise(b, 1e-3, rng);
      obs.push_back(o);
      break;
    }
  }
  const Eigen::Isometry3d T_wrong = T_true * moved(0.8, 0.2);
  const auto r = resolve_pose(obs, T_rig_cam, {{"solved", T_wrong}}, kOptions, 11);
  ASSERT_TRUE(r.has_value());
  EXPECT_LT(translation_error_m(r->estimate.T_world_rig, T_true), 0.05) << "best start " << r->start;
  EXPECT_GT(r->estimate.num_inliers, 90u);
  EXPECT_GE(r->tried, 2u);
  // 40 % inliers: above guard_min_inlier_ratio (0.3) and the drop (0.35 x 250): accepted.
  const GuardCheck g = check_pose(r->estimate, obs.size(), 250, std::nullopt, kDt6Hz, true, kOptions);
  EXPECT_FALSE(g.inlier_collapse) << g.describe();
}

// The adjoint against its definition T Exp(d) T^-1 = Exp(Ad_T d), on
// random poses and perturbations (the closed form vs the exponential).
TEST(PoseGuard, AdjointMatchesItsDefinition) {
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    Vector6d xi, d;
    for (int i = 0; i < 6; ++i) xi[i] = 2.0 * n(rng), d[i] = 0.3 * n(rng);
    const Eigen::Isometry3d T = se3_exp(xi);
    const Eigen::Isometry3d lhs = T * se3_exp(d) * T.inverse();
    const Eigen::Isometry3d rhs = se3_exp(se3_adjoint(T) * d);
    EXPECT_LT((lhs.matrix() - rhs.matrix()).cwiseAbs().maxCoeff(), 1e-9) << "trial " << trial;
  }
}

// A re-anchored map: a rigid error of the anchor, sampled, moves a pose
// 30 m ahead by what the propagated covariance says (Monte Carlo: the
// sample covariance of the pose error matches Ad S Ad^T within 10 %), and
// the heading sigma becomes ~30 m x sigma_yaw of lateral position.
TEST(PoseGuard, AnchorCovarianceIsCarriedToLaterPoses) {
  OdometryOptions o;
  const double lost_s = 2.0;
  const Matrix6d S = extrapolation_covariance(lost_s, o);
  EXPECT_NEAR(std::sqrt(S(0, 0)), 0.5 * o.reinit_accel_sigma_mps2 * 4.0, 1e-12);
  EXPECT_NEAR(std::sqrt(S(5, 5)), 0.5 * o.reinit_angular_accel_sigma_radps2 * 4.0, 1e-12);
  const Eigen::Isometry3d T_anchor = se3_exp((Vector6d() << 5, -2, 0.3, 0.01, -0.02, 0.7).finished());
  Eigen::Isometry3d T_rel = Eigen::Isometry3d::Identity();
  T_rel.translation() = Eigen::Vector3d(30.0, 0.0, 0.0);  // 30 m ahead of the anchor, in its frame
  const Eigen::Isometry3d T_rig = T_anchor * T_rel;
  const Matrix6d C = propagate_anchor_covariance(S, T_anchor, T_rig);
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0.0, 1.0);
  const Eigen::LLT<Matrix6d> llt(S);
  Matrix6d sample = Matrix6d::Zero();
  const int N = 20000;
  for (int i = 0; i < N; ++i) {
    Vector6d z;
    for (int k = 0; k < 6; ++k) z[k] = n(rng);
    const Vector6d da = llt.matrixL() * z;
    // The whole map (and so the rig) placed relative to a perturbed anchor.
    const Eigen::Isometry3d T_rig_true = plus_right(T_anchor, da) * T_rel;
    const Vector6d e = minus_right(T_rig_true, T_rig);
    sample += e * e.transpose() / N;
  }
  // Small-angle model vs the exact samples: same within 10 % on the diagonal.
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(sample(k, k), C(k, k), 0.1 * C(k, k)) << "axis " << k;
  const double sigma_yaw = std::sqrt(S(5, 5));
  EXPECT_NEAR(std::sqrt(C(1, 1)), std::hypot(std::sqrt(S(1, 1)), 30.0 * sigma_yaw), 1e-6);
  double sm = 0, sr = 0;
  EXPECT_TRUE(beyond_noise_gates(C, o, &sm, &sr));
  EXPECT_FALSE(beyond_noise_gates(extrapolation_covariance(0.3, o), o, &sm, &sr)) << sm << " m, " << sr << " rad";
}

}  // namespace
}  // namespace omnislam::estimation
