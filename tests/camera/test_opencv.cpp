// Against OpenCV: pinhole-radtan vs cv::projectPoints / cv::undistortPoints,
// Kannala-Brandt vs cv::fisheye, Mei vs cv::omnidir (opencv_contrib).
#include <opencv2/calib3d.hpp>
#include <opencv2/ccalib/omnidir.hpp>
#include <opencv2/core.hpp>

#include <gtest/gtest.h>

#include "common/camera/camera_model.hpp"
#include "tests/camera/camera_test_util.hpp"

namespace omnislam {
namespace {

cv::Matx33d camera_matrix(double fx, double fy, double cx, double cy) {
  return {fx, 0, cx, 0, fy, cy, 0, 0, 1};
}

/// Points in front of the camera, up to `max_deg` off the axis.
std::vector<cv::Point3d> points_in_front(double max_deg) {
  std::vector<cv::Point3d> out;
  int i = 0;
  for (const Eigen::Vector3d& b : test::sphere_points(3000)) {
    if (b[2] < std::cos(max_deg * M_PI / 180.0)) continue;
    const double s = 0.5 + 0.37 * (i++ % 7);
    out.emplace_back(s * b[0], s * b[1], s * b[2]);
  }
  return out;
}

Eigen::Vector3d eig(const cv::Point3d& p) { return {p.x, p.y, p.z}; }

TEST(OpenCV, PinholeRadtanMatchesProjectPoints) {
  const PinholeRadtan<double> m = [] {
    PinholeRadtan<double>::VecN p;
    p << 460.1, 458.3, 367.2, 248.4, -0.28, 0.074, 2e-4, 1.8e-5, 0.011;
    return PinholeRadtan<double>(p);
  }();
  const auto& k = m.params();
  const std::vector<cv::Point3d> pts = points_in_front(40.0);
  const cv::Matx33d K = camera_matrix(k[0], k[1], k[2], k[3]);
  const std::vector<double> D = {k[4], k[5], k[6], k[7], k[8]};  // same order as ours
  std::vector<cv::Point2d> uv_cv;
  cv::Mat J_cv;  // 2N x (3 rvec + 3 tvec + 2 f + 2 c + 5 dist)
  cv::projectPoints(pts, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, D, uv_cv, J_cv);
  for (size_t i = 0; i < pts.size(); ++i) {
    Eigen::Vector2d uv;
    PinholeRadtan<double>::Mat23 Jp;
    PinholeRadtan<double>::Mat2N Jk;
    ASSERT_TRUE(m.project(eig(pts[i]), &uv, &Jp, &Jk));
    EXPECT_NEAR(uv[0], uv_cv[i].x, 1e-9);
    EXPECT_NEAR(uv[1], uv_cv[i].y, 1e-9);
    for (int r = 0; r < 2; ++r) {
      for (int c = 0; c < 3; ++c)  // d uv / d tvec = d uv / d p_cam at R = I
        EXPECT_NEAR(Jp(r, c), J_cv.at<double>(2 * i + r, 3 + c), 1e-6 * (1 + std::abs(Jp(r, c))));
      for (int c = 0; c < 9; ++c)  // fx fy cx cy k1 k2 p1 p2 k3
        EXPECT_NEAR(Jk(r, c), J_cv.at<double>(2 * i + r, 6 + c), 1e-6 * (1 + std::abs(Jk(r, c))));
    }
  }
}

TEST(OpenCV, PinholeRadtanMatchesUndistortPoints) {
  const PinholeRadtan<double> m = PinholeRadtan<double>::make_default();
  const auto& k = m.params();
  const cv::Matx33d K = camera_matrix(k[0], k[1], k[2], k[3]);
  const std::vector<double> D = {k[4], k[5], k[6], k[7], k[8]};
  std::vector<cv::Point2d> px;
  for (double v = 0; v < 480; v += 29) for (double u = 0; u < 752; u += 31) px.emplace_back(u, v);
  std::vector<cv::Point2d> norm_cv;
  cv::undistortPoints(px, norm_cv, K, D, cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 200, 1e-16));
  for (size_t i = 0; i < px.size(); ++i) {
    Eigen::Vector3d b;
    ASSERT_TRUE(m.unproject({px[i].x, px[i].y}, &b));
    EXPECT_NEAR(b[0] / b[2], norm_cv[i].x, 1e-8) << px[i];
    EXPECT_NEAR(b[1] / b[2], norm_cv[i].y, 1e-8) << px[i];
  }
}

TEST(OpenCV, KannalaBrandtMatchesFisheye) {
  const KannalaBrandt<double> m = KannalaBrandt<double>::make_default();
  const auto& k = m.params();
  const std::vector<cv::Point3d> pts = points_in_front(85.0);
  const cv::Matx33d K = camera_matrix(k[0], k[1], k[2], k[3]);
  const cv::Vec4d D(k[4], k[5], k[6], k[7]);
  std::vector<cv::Point2d> uv_cv;
  cv::fisheye::projectPoints(pts, uv_cv, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, D);
  for (size_t i = 0; i < pts.size(); ++i) {
    Eigen::Vector2d uv;
    ASSERT_TRUE(m.project(eig(pts[i]), &uv));
    EXPECT_NEAR(uv[0], uv_cv[i].x, 1e-8);
    EXPECT_NEAR(uv[1], uv_cv[i].y, 1e-8);
  }
  // And the inverse against cv::fisheye::undistortPoints (normalised x/z).
  std::vector<cv::Point2d> norm_cv;
  std::vector<cv::Point2d> px(uv_cv.begin(), uv_cv.begin() + 200);
  cv::fisheye::undistortPoints(px, norm_cv, K, D, cv::noArray(), cv::noArray(),
                               cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-14));
  for (size_t i = 0; i < px.size(); ++i) {
    Eigen::Vector3d b;
    ASSERT_TRUE(m.unproject({px[i].x, px[i].y}, &b));
    EXPECT_NEAR(b[0] / b[2], norm_cv[i].x, 1e-6 * (1 + std::abs(norm_cv[i].x)));
    EXPECT_NEAR(b[1] / b[2], norm_cv[i].y, 1e-6 * (1 + std::abs(norm_cv[i].y)));
  }
}

TEST(OpenCV, MeiMatchesOmnidir) {
  const Mei<double> m = Mei<double>::make_default();  // CamOdoCal Theta S front
  const auto& k = m.params();
  const std::vector<cv::Point3d> pts = points_in_front(100.0);
  const cv::Matx33d K = camera_matrix(k[0], k[1], k[2], k[3]);
  const cv::Vec4d D(k[5], k[6], k[7], k[8]);
  std::vector<cv::Point2d> uv_cv;
  cv::omnidir::projectPoints(pts, uv_cv, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, k[4], D);
  int n = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    Eigen::Vector2d uv;
    if (!m.project(eig(pts[i]), &uv)) continue;  // beyond the distortion's fold
    ++n;
    EXPECT_NEAR(uv[0], uv_cv[i].x, 1e-8);
    EXPECT_NEAR(uv[1], uv_cv[i].y, 1e-8);
  }
  EXPECT_GT(n, static_cast<int>(pts.size() * 9 / 10));
}

}  // namespace
}  // namespace omnislam
