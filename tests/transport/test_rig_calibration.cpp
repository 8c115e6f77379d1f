// A rig read from a real Kalibr file (Ricoh Theta S, shared data) survives
// Rig -> RigCalibration -> CDR -> RigCalibration -> Rig exactly: same models,
// parameters, poses and valid areas, so every service projects the same
// pixels as the process that read the file.
#include <gtest/gtest.h>

#include "common/camera/rig_io.hpp"
#include "common/msg/cdr.hpp"
#include "common/msg/rig_calibration.hpp"
#include "tests/support/test_data.hpp"

using namespace omnislam;

namespace {
const std::string kCalib = omnislam::test::test_data("theta_s/calibration/");
}

TEST(RigCalibration, KalibrRigSurvivesTheWireExactly) {
  OMNISLAM_NEEDS_TEST_DATA();
  for (const char* file : {"kalibr_ds-none_front.yaml", "kalibr_eucm-none_back.yaml",
                           "kalibr_omni-radtan_front.yaml"}) {
    SCOPED_TRACE(file);
    auto rig = read_kalibr_camchain(kCalib + file);
    ASSERT_TRUE(rig.ok()) << rig.message();
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
    T.translation() = Eigen::Vector3d(0.1, -0.02, 0.5);
    rig->cameras[0].T_rig_cam = T;
    rig->lidar = RigLidar{"lidar0", T.inverse()};

    auto bytes = msg::encode(msg::to_msg(*rig, "theta", 123));
    ASSERT_TRUE(bytes.ok());
    auto decoded = msg::decode<msg::RigCalibration>(*bytes, "omnislam/rig/calibration");
    ASSERT_TRUE(decoded.ok()) << decoded.message();
    auto back = msg::from_msg(*decoded, "omnislam/rig/calibration");
    ASSERT_TRUE(back.ok()) << back.message();

    ASSERT_EQ(back->cameras.size(), rig->cameras.size());
    const auto& a = rig->cameras[0];
    const auto& b = back->cameras[0];
    EXPECT_EQ(b.name, a.name);
    EXPECT_EQ(b.camera.model().name(), a.camera.model().name());
    EXPECT_EQ(b.camera.model().params_vector(), a.camera.model().params_vector());
    EXPECT_EQ(b.camera.width(), a.camera.width());
    EXPECT_TRUE(b.T_rig_cam.isApprox(a.T_rig_cam, 1e-12));
    ASSERT_TRUE(back->lidar.has_value());
    EXPECT_TRUE(back->lidar->T_rig_lidar.isApprox(T.inverse(), 1e-12));
    // Same pixels for the same point.
    const Eigen::Vector3d p_cam(0.3, -0.2, 1.0);
    Eigen::Vector2d uv_a, uv_b;
    ASSERT_EQ(a.camera.project(p_cam, &uv_a), b.camera.project(p_cam, &uv_b));
    EXPECT_EQ(uv_a, uv_b);
  }
}

TEST(RigCalibration, BadCalibrationsAreRejectedWithCameraAndField) {
  OMNISLAM_NEEDS_TEST_DATA();
  auto rig = read_kalibr_camchain(kCalib + "kalibr_ds-none_front.yaml");
  ASSERT_TRUE(rig.ok());
  auto m = msg::to_msg(*rig, "theta", 1);
  m.cameras()[0].model("fisheye-of-dreams");
  auto r = msg::from_msg(m, "omnislam/rig/calibration");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("cameras[0]"), std::string::npos) << r.message();
  EXPECT_NE(r.message().find("fisheye-of-dreams"), std::string::npos) << r.message();
  m = msg::to_msg(*rig, "theta", 1);
  m.cameras()[0].params().pop_back();
  r = msg::from_msg(m, "omnislam/rig/calibration");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("cameras[0]"), std::string::npos) << r.message();
  m = msg::to_msg(*rig, "theta", 1);
  m.cameras()[0].T_rig_cam().rotation().x(0.5);
  r = msg::from_msg(m, "omnislam/rig/calibration");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("quaternion"), std::string::npos) << r.message();
}
