// Rendered checkerboards (render_board.hpp) through known intrinsics of every
// camera model: detection + calibration recover the model's own parameters
// (<= 0.1 % focal length, <= 0.1 px principal point; issue #23).
#include <cmath>
#include <iostream>
#include <random>

#include <gtest/gtest.h>

#include "common/calib/board.hpp"
#include "common/calib/calibrate.hpp"
#include "tests/calib/render_board.hpp"

namespace omnislam {
namespace {

struct Case {
  const char* model;
  std::vector<double> params;
  int width, height;
  double max_theta_rad;  // farthest board centre from the axis
  double min_dist_m, max_dist_m;
  double max_tilt_rad;
};

// Realistic calibrations: the Theta S-like fisheyes of our defaults (640x640,
// > 180 deg) and a pinhole with barrel distortion.
const Case kCases[] = {
    {"pinhole-radtan", {280, 279, 322.5, 241.5, -0.3, 0.09, 1e-4, -2e-4, 0}, 640, 480, 0.6, 0.3, 0.6, 0.7},
    {"kannala-brandt", {191, 190, 321.2, 318.6, 0.012, -0.004, 0.001, -0.0002}, 640, 640, 1.3, 0.2, 0.45, 0.5},
    {"equisolid", {189, 321.3, 319.2, 0.008, 0.03, -0.01, -1e-3, -1e-3, 1.5, -0.4}, 640, 640, 1.3, 0.2, 0.45, 0.5},
    {"eucm", {191.2, 189.6, 320.2, 318.2, 0.6586, 1.0232}, 640, 640, 1.3, 0.2, 0.45, 0.5},
    {"double-sphere", {155.9, 154.4, 320.3, 318.2, -0.1886, 0.6051}, 640, 640, 1.3, 0.2, 0.45, 0.5},
    {"mei", {438.6, 435.1, 321.7, 321.0, 1.305, -0.2559, 0.0117, -1.46e-3, -5.8e-4}, 640, 640,
     1.3, 0.2, 0.45, 0.5},
};

void PrintTo(const Case& c, std::ostream* os) { *os << c.model; }

class Simulated : public ::testing::TestWithParam<Case> {};

TEST_P(Simulated, RecoversItsOwnIntrinsics) {
  const Case& c = GetParam();
  auto model = make_camera_model(c.model, c.params);
  ASSERT_TRUE(model) << model.message();
  Camera cam(*model, c.width, c.height);
  cam.prepare_fast_unprojection();
  calib::BoardSpec board{8, 5, 0.04};
  calib::DetectOptions detect;
  detect.subpix_refine = true;

  // 30 views spread over the field of view, tilted, at the case's distances.
  std::mt19937 rng(23);
  std::uniform_real_distribution<double> U(0, 1);
  calib::CalibrationInput in;
  in.width = c.width;
  in.height = c.height;
  in.board = board;
  int rendered = 0;
  double worst_corner_px = 0, mean_corner_px = 0;
  for (int i = 0; rendered < 30 && i < 300; ++i) {
    const double theta = c.max_theta_rad * std::sqrt(U(rng));
    const double phi = 2 * M_PI * U(rng);
    const double dist = c.min_dist_m + (c.max_dist_m - c.min_dist_m) * U(rng);
    const double tx = c.max_tilt_rad * (2 * U(rng) - 1), ty = c.max_tilt_rad * (2 * U(rng) - 1);
    const double roll = 0.6 * (U(rng) - 0.5) + (i % 2) * M_PI / 2;
    const Eigen::Isometry3d T = test::board_pose(board, theta, phi, dist, tx, ty, roll);
    const cv::Mat img = test::render_board(cam, board, T);
    if (img.empty()) continue;
    calib::BoardDetection d = calib::detect_board(img, board, detect);
    if (!d.found) continue;
    ++rendered;
    // Detected corners against the true projections (row-major order, or
    // reversed for a board seen rotated by 180 deg: both are a valid grid).
    const auto X = board.points_board();
    double e_fwd = 0, e_rev = 0, m_fwd = 0, m_rev = 0;
    for (size_t k = 0; k < X.size(); ++k) {
      Eigen::Vector2d uv;
      ASSERT_TRUE(cam.project(T * X[k], &uv));
      e_fwd = std::max(e_fwd, (uv - d.corners_px[k]).norm());
      e_rev = std::max(e_rev, (uv - d.corners_px[X.size() - 1 - k]).norm());
      m_fwd += (uv - d.corners_px[k]).norm() / X.size();
      m_rev += (uv - d.corners_px[X.size() - 1 - k]).norm() / X.size();
    }
    const bool fwd = m_fwd < m_rev;
    worst_corner_px = std::max(worst_corner_px, fwd ? e_fwd : e_rev);
    mean_corner_px += (fwd ? m_fwd : m_rev);
    in.views.push_back({"view" + std::to_string(i), d.corners_px});
  }
  ASSERT_GE(rendered, 26) << c.model;
  mean_corner_px /= rendered;
  std::cout << "[calib sim] " << c.model << ": " << rendered << " views; detected corners vs true "
            << "projections: mean " << mean_corner_px << " px, worst " << worst_corner_px << " px\n";
  // Measured: mean 0.03-0.04 px, worst 0.15-0.3 px (SB + cornerSubPix).
  EXPECT_LT(mean_corner_px, 0.08) << c.model;
  EXPECT_LT(worst_corner_px, 0.6) << c.model;

  calib::FitOptions opt;
  opt.model = c.model;
  auto r = calib::calibrate(in, opt);
  ASSERT_TRUE(r) << r.message();
  std::cout << "[calib sim] " << c.model << ": RMS " << r->overall_rms_px << " px, "
            << r->inlier_views << "/" << in.views.size() << " views;";
  for (size_t i = 0; i < r->params.size(); ++i)
    std::cout << " " << r->param_names[i] << " " << r->params[i] << " (true " << c.params[i]
              << ", 1-sigma " << r->sigma[i] << ")";
  std::cout << "\n";
  EXPECT_LT(r->overall_rms_px, 0.1) << c.model;
  EXPECT_EQ(r->inlier_views, static_cast<int>(in.views.size())) << c.model;
  const std::string name = c.model;
  std::vector<int> focal = {0, 1}, centre = {2, 3};
  if (name == "equisolid") focal = {0}, centre = {1, 2};
  for (int i : focal)
    EXPECT_LT(std::abs(r->params[i] / c.params[i] - 1), 1e-3) << c.model << " " << r->param_names[i];
  if (name == "equisolid") {  // horizontal focal length f + b1
    EXPECT_LT(std::abs((r->params[0] + r->params[8]) / (c.params[0] + c.params[8]) - 1), 1e-3);
  }
  for (int i : centre) EXPECT_LT(std::abs(r->params[i] - c.params[i]), 0.1) << c.model << " " << r->param_names[i];
  // The 1-sigma are consistent with the errors (no parameter off by > 4 sigma).
  for (size_t i = 0; i < r->params.size(); ++i) {
    EXPECT_TRUE(std::isfinite(r->sigma[i]) && r->sigma[i] > 0) << c.model << " " << r->param_names[i];
    EXPECT_LT(std::abs(r->params[i] - c.params[i]), 4 * r->sigma[i] + 1e-12)
        << c.model << " " << r->param_names[i];
  }
}

INSTANTIATE_TEST_SUITE_P(Calib, Simulated, ::testing::ValuesIn(kCases),
                         [](const auto& info) {
                           std::string n = info.param.model;
                           for (char& ch : n)
                             if (ch == '-') ch = '_';
                           return n;
                         });

}  // namespace
}  // namespace omnislam
