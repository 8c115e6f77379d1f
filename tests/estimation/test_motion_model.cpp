// MotionModel: the one constant-velocity predictor (odometry and optimiser node).
#include <gtest/gtest.h>

#include "fusion/estimation/motion_model.hpp"
#include "fusion/estimation/world_anchor.hpp"

namespace omnislam::estimation {
namespace {

Eigen::Isometry3d on_screw(double t_s) {  // a constant body twist: 2 m/s forward, 0.6 rad/s yaw
  Vector6d v;
  v << 2.0, 0.0, 0.0, 0.0, 0.0, 0.6;
  Eigen::Isometry3d T0 = Eigen::Isometry3d::Identity();
  T0.translation() = Eigen::Vector3d(1.0, -2.0, 0.5);
  return T0 * se3_exp(v * t_s);
}

TEST(MotionModel, EmptyHoldsIdentityAndOnePoseIsHeld) {
  MotionModel m;
  EXPECT_TRUE(m.empty());
  EXPECT_TRUE(m.predict(5).isApprox(Eigen::Isometry3d::Identity()));
  m.push(100, on_screw(0.3));
  EXPECT_TRUE(m.predict(200).isApprox(on_screw(0.3)));
  EXPECT_TRUE(m.hold().isApprox(on_screw(0.3)));
}

TEST(MotionModel, AConstantTwistIsPredictedExactly) {
  MotionModel m;
  m.push(s_to_ns(1.0), on_screw(1.0));
  m.push(s_to_ns(1.1), on_screw(1.1));
  const Eigen::Isometry3d T = m.predict(s_to_ns(1.35));
  EXPECT_LT(translation_error_m(T, on_screw(1.35)), 1e-9);
  EXPECT_LT(rotation_error_rad(T, on_screw(1.35)), 1e-9);
  // Capped extrapolation: at most max_dt_s beyond the last pose.
  EXPECT_LT(translation_error_m(m.predict(s_to_ns(9.0), 0.5), on_screw(1.6)), 1e-9);
  EXPECT_NEAR(m.dt_s(s_to_ns(1.35)), 0.25, 1e-12);
}

TEST(MotionModel, ANonPositiveIntervalHoldsAndACorrectionMovesBothPoses) {
  MotionModel m;
  m.set(MotionModel::StampedPose{10, on_screw(0.0)}, MotionModel::StampedPose{10, on_screw(0.1)});
  EXPECT_TRUE(m.predict(20).isApprox(on_screw(0.1)));
  m.push(20, on_screw(0.2));
  Eigen::Isometry3d C = Eigen::Isometry3d::Identity();
  C.translation() = Eigen::Vector3d(0.0, 0.0, 1.0);
  m.correct(C);
  EXPECT_TRUE(m.prev()->second.isApprox(C * on_screw(0.1)));
  EXPECT_TRUE(m.last()->second.isApprox(C * on_screw(0.2)));
}

// After a restart the new odometry's world (its rig at its first frame) is
// anchored at the prediction: the published trajectory goes on.
TEST(WorldAnchor, ARestartIsAnchoredAtThePrediction) {
  WorldAnchor a;
  for (int k = 0; k < 3; ++k) a.publish(s_to_ns(0.1 * k), on_screw(0.1 * k), true);
  a.restart();
  // The new odometry: initialising at identity, then its first tracked pose.
  a.anchor(s_to_ns(0.3), Eigen::Isometry3d::Identity(), true);
  EXPECT_LT(translation_error_m(a.publish(s_to_ns(0.3), Eigen::Isometry3d::Identity(), false), on_screw(0.3)), 1e-9);
  a.anchor(s_to_ns(0.4), Eigen::Isometry3d::Identity(), false);  // initialised at this frame: anchored, then fixed
  const Eigen::Isometry3d T_odom_rig = on_screw(0.4).inverse() * on_screw(0.5);
  EXPECT_LT(translation_error_m(a.publish(s_to_ns(0.4), Eigen::Isometry3d::Identity(), true), on_screw(0.4)), 1e-9);
  a.anchor(s_to_ns(0.5), T_odom_rig, false);  // no longer pending: no effect
  EXPECT_LT(translation_error_m(a.publish(s_to_ns(0.5), T_odom_rig, true), on_screw(0.5)), 1e-9);
  EXPECT_LT(translation_error_m(a.last_T_odom_rig(), T_odom_rig), 1e-12);
}

}  // namespace
}  // namespace omnislam::estimation
