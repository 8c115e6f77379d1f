// Real data: the Ricoh Theta S dual fisheye (shared/data/theta_s, from
// RobInLabUJI/ricoh_camera, Apache-2.0).
// 1. Different models of the same lens agree on bearings.
// 2. Checkerboard corners (8x5 inner, 0.03 m) found by OpenCV, unprojected by
//    each model, fit a board pose with a reprojection RMS close to the
//    calibration's own residual; a wrong formula or parameter order would not.
#include <glob.h>

#include <algorithm>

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

// Per-image reprojection RMS (the definition docs/calibration.md gives and
// omnislam-calibrate reports): the board pose of each image refined by
// minimising the pixel error through the model (fit_board; Ceres LM over the
// same corners gives the same numbers to 6 digits), RMS of the 2-D error
// norm over the image's corners, sqrt(sum |e|^2 / n). "Overall" pools the
// corners of the inlier images; an image whose RMS is above 3x the median
// is an outlier frame and is reported apart.
//
// Issue #23 asked why this test reported 0.377 px (small-board DS) and
// 0.442 px (DS) while an independent check found 0.156-0.163 px: the
// definition and the pose fit are the same; the old number pooled every
// image, and two front frames (front0018: board past 90 deg at the rim of
// the image circle; front0060: board 16 cm from the lens) have 1.3 and
// 1.9 px through Kalibr's DS (1.0 and 1.2 px through a DS fitted to these
// frames themselves, so no intrinsics fix them: a residual growing column by
// column along the board, not a lens model error). They dominate a pooled
// RMS: without them it is 0.167 px (DS) and 0.169 px (small-board DS).
struct BoardStats {
  std::vector<double> image_rms;  // per image, px
  double median_image_rms = 0;
  double overall_rms = 0;         // inlier images pooled, px
  double all_rms = 0;             // every image pooled, px
  int images = 0, outliers = 0;
};

BoardStats board_stats(const Camera& cam) {
  const Views& v = front_views();
  BoardStats s;
  std::vector<std::vector<double>> r2s;
  for (const auto& c : v.corners) {
    std::vector<double> r2 = fit_board(cam, c, v.board);
    if (r2.empty()) continue;
    double sum = 0;
    for (double x : r2) sum += x;
    s.image_rms.push_back(std::sqrt(sum / r2.size()));
    r2s.push_back(std::move(r2));
  }
  s.images = static_cast<int>(r2s.size());
  if (r2s.empty()) return s;
  std::vector<double> sorted = s.image_rms;
  std::sort(sorted.begin(), sorted.end());
  const size_t m = sorted.size();
  s.median_image_rms = m % 2 ? sorted[m / 2] : 0.5 * (sorted[m / 2 - 1] + sorted[m / 2]);
  double sum_in = 0, sum_all = 0;
  size_t n_in = 0, n_all = 0;
  for (size_t i = 0; i < r2s.size(); ++i) {
    const bool inlier = s.image_rms[i] <= 3 * s.median_image_rms;
    for (double x : r2s[i]) {
      sum_all += x;
      if (inlier) sum_in += x;
    }
    n_all += r2s[i].size();
    if (inlier) n_in += r2s[i].size();
    else ++s.outliers;
  }
  s.overall_rms = std::sqrt(sum_in / n_in);
  s.all_rms = std::sqrt(sum_all / n_all);
  return s;
}

double board_rms(const Camera& cam) { return board_stats(cam).overall_rms; }

TEST(ThetaS, CheckerboardFitsEveryModelOfTheFrontLens) {
  OMNISLAM_NEEDS_TEST_DATA();
  const Views& v = front_views();
  ASSERT_GE(v.corners.size(), 31u) << "findChessboardCornersSB finds the board in 32/33";
  struct Entry {
    const char* what;
    Camera cam;
    double limit_px;
  };
  // Measured overall RMS (inlier frames): 0.164-0.169 px for all five
  // (omni-radtan also drops a third frame); limits ~2x.
  // Kalibr reports a residual std of ~0.2 px per axis (0.29 px 2-D RMS) on
  // its own large-board capture.
  const Entry entries[] = {
      {"camodocal mei", camodocal("front"), 0.35},
      {"kalibr smallboard ds", kalibr("kalibr_smallboard_ds-none_front.yaml"), 0.35},
      {"kalibr ds", kalibr("kalibr_ds-none_front.yaml"), 0.35},
      {"kalibr eucm", kalibr("kalibr_eucm-none_front.yaml"), 0.35},
      {"kalibr omni-radtan", kalibr("kalibr_omni-radtan_front.yaml"), 0.35},
  };
  for (const Entry& e : entries) {
    const BoardStats s = board_stats(e.cam);
    std::cout << "[theta_s] board fit, " << e.what << ": overall RMS " << s.overall_rms
              << " px over " << s.images - s.outliers << " images (median per-image "
              << s.median_image_rms << " px; " << s.outliers << " outlier frames; all "
              << s.images << " images pooled " << s.all_rms << " px)\n";
    EXPECT_EQ(s.images, static_cast<int>(v.corners.size())) << e.what;
    EXPECT_LT(s.overall_rms, e.limit_px) << e.what;
    // front0018 and front0060 (see above); a wrong calibration would make
    // most frames outliers or none.
    EXPECT_LE(s.outliers, 3) << e.what;
    EXPECT_GE(s.outliers, 1) << e.what;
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
