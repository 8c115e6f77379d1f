// omnislam-calibrate end to end: two rendered cameras (DS + EUCM, 40 deg
// apart) written as PNG folders; the CLI fits both, finds T_cam0_cam1 and
// writes files that our readers load back with the true values.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>
#include <sstream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "common/camera/rig_io.hpp"
#include "tests/calib/render_board.hpp"

namespace omnislam {
namespace {

namespace fs = std::filesystem;

TEST(CalibrateCli, TwoRenderedCamerasEndToEnd) {
  const fs::path root = fs::path(::testing::TempDir()) / "omnislam_calib_cli";
  fs::remove_all(root);
  fs::create_directories(root / "cam0");
  fs::create_directories(root / "cam1");
  const std::vector<double> p0 = {155.9, 154.4, 320.3, 318.2, -0.1886, 0.6051};
  const std::vector<double> p1 = {191.2, 189.6, 320.2, 318.2, 0.6586, 1.0232};
  const Camera cam0(*make_camera_model("double-sphere", p0), 640, 640);
  const Camera cam1(*make_camera_model("eucm", p1), 640, 640);
  Eigen::Isometry3d T_c0_c1 = Eigen::Isometry3d::Identity();
  T_c0_c1.linear() = Eigen::AngleAxisd(40 * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix();
  T_c0_c1.translation() = Eigen::Vector3d(0.08, 0.01, -0.02);
  const calib::BoardSpec board{8, 5, 0.04};
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> U(0, 1);
  int written = 0;
  for (int k = 0; written < 16 && k < 200; ++k) {
    // Half the moments between the two axes, the rest anywhere for one
    // camera only (the other image then has no board).
    const bool both = k % 2 == 0;
    const double theta = both ? (20 + 25 * (U(rng) - 0.5)) * M_PI / 180 : 1.2 * std::sqrt(U(rng));
    const double phi = both ? 0.4 * (U(rng) - 0.5) : 2 * M_PI * U(rng);
    const Eigen::Isometry3d T_b = test::board_pose(board, theta, phi, 0.2 + 0.2 * U(rng),
                                                   0.8 * (U(rng) - 0.5), 0.8 * (U(rng) - 0.5),
                                                   0.5 * (U(rng) - 0.5));
    // Odd moments: the board for cam1 in cam1's own frame.
    const Eigen::Isometry3d T_c0_b = both ? T_b : T_c0_c1 * T_b;
    cv::Mat i0 = test::render_board(cam0, board, T_c0_b);
    cv::Mat i1 = test::render_board(cam1, board, T_c0_c1.inverse() * T_c0_b);
    if (both && (i0.empty() || i1.empty())) continue;
    if (!both && i1.empty()) continue;
    if (i0.empty()) i0 = cv::Mat(640, 640, CV_8U, cv::Scalar(110));
    char name[32];
    std::snprintf(name, sizeof name, "%03d.png", written);
    cv::imwrite((root / "cam0" / name).string(), i0);
    cv::imwrite((root / "cam1" / name).string(), i1);
    ++written;
  }
  ASSERT_EQ(written, 16);
  const std::string cmd = std::string(OMNISLAM_CALIBRATE_BIN) + " --images " + (root / "cam0").string() +
                          " --images " + (root / "cam1").string() +
                          " --board 8x5 --square 0.04 --model double-sphere --quiet --out " +
                          (root / "out").string() + " > " + (root / "stdout.txt").string() + " 2>&1";
  const int rc = std::system(cmd.c_str());
  std::ifstream out_file(root / "stdout.txt");
  std::stringstream out;
  out << out_file.rdbuf();
  std::cout << out.str();
  ASSERT_EQ(rc, 0) << out.str();
  EXPECT_NE(out.str().find("double-sphere T_cam0_cam1:"), std::string::npos);
  EXPECT_TRUE(fs::exists(root / "out" / "report.txt"));
  EXPECT_TRUE(fs::exists(root / "out" / "double-sphere" / "coverage_cam0.png"));
  EXPECT_FALSE(cv::imread((root / "out" / "double-sphere" / "coverage_cam1.png").string()).empty());

  auto rig = read_rig_yaml((root / "out" / "double-sphere" / "rig.yaml").string());
  ASSERT_TRUE(rig) << rig.message();
  auto kalibr = read_kalibr_camchain((root / "out" / "double-sphere" / "camchain.yaml").string());
  ASSERT_TRUE(kalibr) << kalibr.message();
  ASSERT_EQ(rig->cameras.size(), 2u);
  ASSERT_EQ(kalibr->cameras.size(), 2u);
  for (const Rig* r : {&*rig, &*kalibr}) {
    const auto q0 = r->cameras[0].camera.model().params_vector();
    const Eigen::Isometry3d T = r->cameras[0].T_rig_cam.inverse() * r->cameras[1].T_rig_cam;
    const double rot_deg = Eigen::AngleAxisd(T.linear().transpose() * T_c0_c1.linear()).angle() * 180 / M_PI;
    const double trans_mm = (T.translation() - T_c0_c1.translation()).norm() * 1000;
    std::cout << "[calib cli] cam0 fx " << q0[0] << " (true " << p0[0] << "), cx " << q0[2]
              << "; T_cam0_cam1 off by " << rot_deg << " deg, " << trans_mm << " mm\n";
    // Measured (default detection, no cornerSubPix, 16 views): fx 0.58 %,
    // cx 0.12 px, 0.036 deg, 1.1 mm; limits ~2x.
    EXPECT_LT(std::abs(q0[0] / p0[0] - 1), 1.2e-2);
    EXPECT_LT(std::abs(q0[2] - p0[2]), 0.25);
    EXPECT_LT(rot_deg, 0.08);
    EXPECT_LT(trans_mm, 2.5);
  }
}

}  // namespace
}  // namespace omnislam
