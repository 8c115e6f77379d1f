// Real data: the Ricoh Theta S dual fisheye (shared/data/theta_s, from
// RobInLabUJI/ricoh_camera, Apache-2.0).
// 1. Different models of the same lens agree on bearings.
// 2. Checkerboard corners (8x5 inner, 0.03 m) found by OpenCV, unprojected by
//    each model, fit a board pose with a reprojection RMS close to the
//    calibration's own residual; a wrong formula or parameter order would not.
#include <glob.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <gtest/gtest.h>

#include "common/camera/rig_io.hpp"
#include "tests/camera/camera_test_util.hpp"

namespace omnislam {
namespace {

using test::angle_between;

Camera kalibr(const std::string& file) {
  auto rig = read_kalibr_camchain(test::test_data("theta_s/calibration/" + file));
  EXPECT_TRUE(rig) << rig.message();
  return rig ? rig->cameras[0].camera : Camera();
}

Camera camodocal(const std::string& lens) {
  auto c = read_camodocal_yaml(test::test_data("theta_s/calibration/camodocal_mei_" + lens + ".yaml"));
  EXPECT_TRUE(c) << c.message();
  return c ? c->camera : Camera();
}

/// Largest angle (deg) between the bearings of two cameras over pixels whose
/// distance from (cx, cy) is in [r0, r1).
double max_disagreement_deg(const Camera& a, const Camera& b, double cx, double cy, double r0,
                            double r1) {
  double worst = 0;
  int n = 0;
  for (double v = cy - r1; v <= cy + r1; v += 2) {
    for (double u = cx - r1; u <= cx + r1; u += 2) {
      const double r = std::hypot(u - cx, v - cy);
      if (r < r0 || r >= r1) continue;
      Eigen::Vector3d ba, bb;
      if (!a.unproject({u, v}, &ba) || !b.unproject({u, v}, &bb)) continue;
      ++n;
      worst = std::max(worst, angle_between(ba, bb));
    }
  }
  EXPECT_GT(n, 100);
  return worst * 180 / M_PI;
}

TEST(ThetaS, ModelsOfTheSameLensAgreeOnBearings) {
  OMNISLAM_NEEDS_TEST_DATA();
  for (const std::string lens : {"front", "back"}) {
    const Camera ds = kalibr("kalibr_ds-none_" + lens + ".yaml");
    const Camera eucm = kalibr("kalibr_eucm-none_" + lens + ".yaml");
    const Camera omni = kalibr("kalibr_omni-radtan_" + lens + ".yaml");
    const Camera ds_small = kalibr("kalibr_smallboard_ds-none_" + lens + ".yaml");
    const Camera mei = camodocal(lens);
    const double cx = ds.model().params_vector()[2], cy = ds.model().params_vector()[3];
    struct Pair {
      const char* what;
      const Camera* a;
      const Camera* b;
      double r1, limit_front_deg, limit_back_deg;
    };
    // README (front lens): DS vs EUCM within 0.16 deg to 250 px, 0.55 deg at
    // 300 px; the two DS calibrations (different boards) within 0.5 deg. We
    // measure 0.62 deg (front) / 0.47 deg (back) between the DS calibrations
    // already within 50 px of the centre, 0.68 / 0.62 deg within 200 px:
    // their principal points differ by ~1.6 px (~0.5 deg at 190 px/rad), a
    // calibration difference, not a model one; the limits allow for it.
    const Pair pairs[] = {
        {"ds-ds_small", &ds, &ds_small, 50, 0.75, 0.7},
        {"ds-eucm", &ds, &eucm, 250, 0.2, 0.3},
        {"ds-eucm", &ds, &eucm, 300, 0.6, 0.65},
        {"ds-omni", &ds, &omni, 250, 0.45, 0.4},
        {"eucm-omni", &eucm, &omni, 250, 0.5, 0.4},
        {"ds-ds_small", &ds, &ds_small, 200, 0.75, 0.7},
        {"ds-ds_small", &ds, &ds_small, 250, 0.75, 0.85},
        // Same small-board capture: CamOdoCal Mei vs Kalibr DS. (The back
        // CamOdoCal fit is extreme, xi = 3.0 and k2 = 7.6: 0.97 deg.)
        {"ds_small-camodocal_mei", &ds_small, &mei, 250, 0.55, 1.1},
    };
    for (const Pair& p : pairs) {
      const double deg = max_disagreement_deg(*p.a, *p.b, cx, cy, 0, p.r1);
      std::cout << "[theta_s] " << lens << " " << p.what << " within " << p.r1
                << " px: max " << deg << " deg\n";
      EXPECT_LT(deg, lens == "front" ? p.limit_front_deg : p.limit_back_deg)
          << lens << " " << p.what << " r < " << p.r1;
    }
  }
}

// ------------------------------------------------------------ board poses ---

constexpr int kCols = 8, kRows = 5;
constexpr double kSquare = 0.03;

struct Views {
  std::vector<std::vector<Eigen::Vector2d>> corners;  // per image, row-major 8x5
  std::vector<Eigen::Vector3d> board;                 // board frame, z = 0
};

const Views& front_views() {
  static const Views views = [] {
    Views v;
    for (int r = 0; r < kRows; ++r)
      for (int c = 0; c < kCols; ++c) v.board.emplace_back(c * kSquare, r * kSquare, 0.0);
    glob_t g;
    const std::string pattern = test::test_data("theta_s/front/*.png");
    if (glob(pattern.c_str(), 0, nullptr, &g) == 0) {
      for (size_t i = 0; i < g.gl_pathc; ++i) {
        const cv::Mat img = cv::imread(g.gl_pathv[i], cv::IMREAD_GRAYSCALE);
        std::vector<cv::Point2f> pts;
        // README: with these flags SB finds the board in 32/33 front images.
        const int flags = cv::CALIB_CB_EXHAUSTIVE | cv::CALIB_CB_ACCURACY;
        if (img.empty() || !cv::findChessboardCornersSB(img, cv::Size(kCols, kRows), pts, flags))
          continue;
        std::vector<Eigen::Vector2d> c;
        for (const auto& p : pts) c.emplace_back(p.x, p.y);
        v.corners.push_back(c);
      }
      globfree(&g);
    }
    return v;
  }();
  return views;
}

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0, -v[2], v[1], v[2], 0, -v[0], -v[1], v[0], 0;
  return S;
}

/// Board pose from bearings: DLT homography b ~ H (X, Y, 1) (valid for any
/// direction, also beyond 90 deg), then Gauss-Newton on pixel residuals
/// through the camera's projection. Returns the squared residuals.
std::vector<double> fit_board(const Camera& cam, const std::vector<Eigen::Vector2d>& corners,
                              const std::vector<Eigen::Vector3d>& board) {
  const size_t n = corners.size();
  Eigen::MatrixXd A(2 * n, 9);
  for (size_t i = 0; i < n; ++i) {
    Eigen::Vector3d b;
    if (!cam.unproject(corners[i], &b)) return {};
    const Eigen::RowVector3d X(board[i][0], board[i][1], 1.0);
    // rows of [b]x (H X) = 0, H row-major in h
    A.row(2 * i) << Eigen::RowVector3d::Zero(), -b[2] * X, b[1] * X;
    A.row(2 * i + 1) << b[2] * X, Eigen::RowVector3d::Zero(), -b[0] * X;
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  const Eigen::VectorXd h = svd.matrixV().col(8);
  Eigen::Matrix3d H;
  H << h.segment<3>(0).transpose(), h.segment<3>(3).transpose(), h.segment<3>(6).transpose();
  H /= H.col(0).norm();
  Eigen::Vector3d b0;
  cam.unproject(corners[0], &b0);
  if (b0.dot(H * Eigen::Vector3d(board[0][0], board[0][1], 1)) < 0) H = -H;
  Eigen::Matrix3d R;
  R << H.col(0), H.col(1), H.col(0).cross(H.col(1));
  Eigen::JacobiSVD<Eigen::Matrix3d> rs(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  R = rs.matrixU() * rs.matrixV().transpose();
  Eigen::Vector3d t = H.col(2) * 2.0 / (H.col(0).norm() + H.col(1).norm());

  std::vector<double> r2(n);
  for (int it = 0; it < 30; ++it) {
    Eigen::Matrix<double, 6, 6> JtJ = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> Jtr = Eigen::Matrix<double, 6, 1>::Zero();
    for (size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d p = R * board[i] + t;
      Eigen::Vector2d uv;
      Eigen::Matrix<double, 2, 3> Jp;
      if (!cam.model().project(p, &uv, &Jp)) return {};
      const Eigen::Vector2d res = uv - corners[i];
      r2[i] = res.squaredNorm();
      Eigen::Matrix<double, 2, 6> J;
      J << -Jp * skew(R * board[i]), Jp;  // left-multiplied rotation update
      JtJ += J.transpose() * J;
      Jtr += J.transpose() * res;
    }
    const Eigen::Matrix<double, 6, 1> dx = -JtJ.ldlt().solve(Jtr);
    R = Eigen::AngleAxisd(dx.head<3>().norm(),
                          dx.head<3>().norm() > 0 ? dx.head<3>().normalized() : Eigen::Vector3d::UnitX())
            .toRotationMatrix() *
        R;
    t += dx.tail<3>();
    if (dx.norm() < 1e-12) break;
  }
  return r2;
}

double board_rms(const Camera& cam, int* images = nullptr) {
  const Views& v = front_views();
  double sum = 0;
  size_t count = 0;
  int ok = 0;
  for (const auto& c : v.corners) {
    const std::vector<double> r2 = fit_board(cam, c, v.board);
    if (r2.empty()) continue;
    ++ok;
    for (double x : r2) sum += x;
    count += r2.size();
  }
  if (images) *images = ok;
  return count ? std::sqrt(sum / count) : 1e9;
}

TEST(ThetaS, CheckerboardFitsEveryModelOfTheFrontLens) {
  OMNISLAM_NEEDS_TEST_DATA();
  const Views& v = front_views();
  ASSERT_GE(v.corners.size(), 31u) << "findChessboardCornersSB finds the board in 32/33";
  struct Entry {
    const char* what;
    Camera cam;
    double limit_px;
  };
  // Kalibr's reported residual std is ~0.2 px per axis (RMS ~0.29 px) for the
  // large board of another capture; these are small-board frames with SB
  // corners, and a pose per image is fitted (6 dof per 40 corners).
  const Entry entries[] = {
      {"camodocal mei", camodocal("front"), 0.6},
      {"kalibr smallboard ds", kalibr("kalibr_smallboard_ds-none_front.yaml"), 0.6},
      {"kalibr ds", kalibr("kalibr_ds-none_front.yaml"), 0.8},
      {"kalibr eucm", kalibr("kalibr_eucm-none_front.yaml"), 0.8},
      {"kalibr omni-radtan", kalibr("kalibr_omni-radtan_front.yaml"), 0.8},
  };
  for (const Entry& e : entries) {
    int images = 0;
    const double rms = board_rms(e.cam, &images);
    std::cout << "[theta_s] board fit, " << e.what << ": RMS " << rms << " px over " << images
              << " images\n";
    EXPECT_EQ(images, static_cast<int>(v.corners.size())) << e.what;
    EXPECT_LT(rms, e.limit_px) << e.what;
  }
}

// The same fit detects a wrong model: a wrong alpha, or the DS parameters read
// as a Mei model (alpha taken as xi, a parameter-order mix-up between models),
// make the residual several times larger.
TEST(ThetaS, CheckerboardFitRejectsWrongModels) {
  OMNISLAM_NEEDS_TEST_DATA();
  const Camera good = kalibr("kalibr_smallboard_ds-none_front.yaml");
  const double rms_good = board_rms(good);
  std::vector<double> p = good.model().params_vector();
  std::vector<double> wrong_alpha = p;
  wrong_alpha[5] = 0.5;  // alpha 0.665 -> 0.5
  auto as_camera = [&](const char* model, const std::vector<double>& q) {
    auto m = make_camera_model(model, q);
    EXPECT_TRUE(m) << m.message();
    return Camera(*m, good.width(), good.height());
  };
  const double rms_alpha = board_rms(as_camera("double-sphere", wrong_alpha));
  const double rms_swapped = board_rms(as_camera("mei", {p[0], p[1], p[2], p[3], p[5], 0, 0, 0, 0}));
  std::cout << "[theta_s] board fit, wrong models: alpha 0.5 " << rms_alpha
            << " px, DS read as Mei " << rms_swapped << " px (good " << rms_good << ")\n";
  EXPECT_GT(rms_alpha, 3 * rms_good);
  EXPECT_GT(rms_swapped, 3 * rms_good);
}

}  // namespace
}  // namespace omnislam
