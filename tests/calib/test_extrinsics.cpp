// Two rendered cameras (DS and EUCM, 40 deg apart) seeing the board at the
// same moments: calibrate_pair recovers their known T_cam0_cam1.
#include <cmath>
#include <iostream>
#include <random>

#include <gtest/gtest.h>

#include "common/calib/extrinsics.hpp"
#include "tests/calib/render_board.hpp"

namespace omnislam {
namespace {

TEST(CalibExtrinsics, RecoversTheRelativePoseOfTwoRenderedCameras) {
  auto m0 = make_camera_model("double-sphere", {155.9, 154.4, 320.3, 318.2, -0.1886, 0.6051});
  auto m1 = make_camera_model("eucm", {191.2, 189.6, 320.2, 318.2, 0.6586, 1.0232});
  ASSERT_TRUE(m0 && m1);
  const Camera cam0(*m0, 640, 640), cam1(*m1, 640, 640);
  Eigen::Isometry3d T_c0_c1 = Eigen::Isometry3d::Identity();
  T_c0_c1.linear() = Eigen::AngleAxisd(40 * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix() *
                     Eigen::AngleAxisd(3 * M_PI / 180, Eigen::Vector3d::UnitX()).toRotationMatrix();
  T_c0_c1.translation() = Eigen::Vector3d(0.08, 0.01, -0.02);
  const calib::BoardSpec board{8, 5, 0.04};
  calib::DetectOptions detect;
  detect.subpix_refine = true;

  calib::CalibrationInput in0{640, 640, board, {}}, in1{640, 640, board, {}};
  calib::CameraCalibration c0, c1;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(0, 1);
  int moments = 0;
  for (int k = 0; moments < 10 && k < 100; ++k) {
    // Board between the two optical axes (cam1's axis is 40 deg about y).
    const double theta = (20 + 25 * (U(rng) - 0.5)) * M_PI / 180;
    const double phi = 0.4 * (U(rng) - 0.5);
    const Eigen::Isometry3d T_c0_b = test::board_pose(board, theta, phi, 0.25 + 0.15 * U(rng),
                                                      0.6 * (U(rng) - 0.5), 0.6 * (U(rng) - 0.5),
                                                      0.5 * (U(rng) - 0.5));
    const Eigen::Isometry3d T_c1_b = T_c0_c1.inverse() * T_c0_b;
    const cv::Mat i0 = test::render_board(cam0, board, T_c0_b);
    const cv::Mat i1 = test::render_board(cam1, board, T_c1_b);
    if (i0.empty() || i1.empty()) continue;
    const auto d0 = calib::detect_board(i0, board, detect);
    const auto d1 = calib::detect_board(i1, board, detect);
    if (!d0.found || !d1.found) continue;
    in0.views.push_back({"m" + std::to_string(k), d0.corners_px});
    in1.views.push_back({"m" + std::to_string(k), d1.corners_px});
    c0.moment.push_back(k);
    c1.moment.push_back(k);
    ++moments;
  }
  ASSERT_GE(moments, 8);
  // Poses per view with the true intrinsics (the extrinsic step alone).
  auto r0 = calib::evaluate_camera(in0, cam0, {});
  auto r1 = calib::evaluate_camera(in1, cam1, {});
  ASSERT_TRUE(r0 && r1) << r0.message() << r1.message();
  c0.input = &in0, c0.result = &*r0;
  c1.input = &in1, c1.result = &*r1;
  auto e = calib::calibrate_pair(c0, c1);
  ASSERT_TRUE(e) << e.message();
  const double rot_deg =
      Eigen::AngleAxisd(e->T_cam_i_cam_j.linear().transpose() * T_c0_c1.linear()).angle() * 180 / M_PI;
  const double trans_mm = (e->T_cam_i_cam_j.translation() - T_c0_c1.translation()).norm() * 1000;
  std::cout << "[calib extrinsics] " << e->moments << " moments: rotation error " << rot_deg
            << " deg, translation error " << trans_mm << " mm, RMS " << e->rms_px
            << " px (initial per-moment spread " << e->spread_deg << " deg, " << e->spread_m * 1000
            << " mm)\n";
  EXPECT_EQ(e->moments, moments);
  // Measured 0.0083 deg and 0.037 mm (0.06 px corners); limits ~2x.
  EXPECT_LT(rot_deg, 0.02);
  EXPECT_LT(trans_mm, 0.08);
  EXPECT_LT(e->rms_px, 0.1);

  // No common moment: a clear error.
  calib::CameraCalibration c1_shifted = c1;
  for (int& m : c1_shifted.moment) m += 1000;
  auto none = calib::calibrate_pair(c0, c1_shifted);
  ASSERT_FALSE(none);
  EXPECT_EQ(none.message(), "no synchronised moment where both cameras see the board (inlier views)");

  // Moments paired wrongly (camera 1's views shifted by one): an error, not
  // a pose.
  calib::CameraCalibration c1_wrong = c1;
  for (size_t v = 0; v < c1_wrong.moment.size(); ++v)
    c1_wrong.moment[v] = c1.moment[(v + 1) % c1.moment.size()];
  auto wrong = calib::calibrate_pair(c0, c1_wrong);
  ASSERT_FALSE(wrong);
  EXPECT_EQ(wrong.message().rfind("extrinsics: no single T_cam_i_cam_j fits the 10 moments", 0), 0u)
      << wrong.message();
}

}  // namespace
}  // namespace omnislam
