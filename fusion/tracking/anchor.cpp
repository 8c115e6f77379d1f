#include "fusion/tracking/anchor.hpp"

#include <cmath>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>

namespace omnislam::tracking {
namespace {

// Bilinear sample of an 8-bit image at (x, y); the caller keeps (x, y) in
// [0, cols - 1) x [0, rows - 1).
inline float bilinear(const cv::Mat& image, double x, double y) {
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const float fx = static_cast<float>(x - x0), fy = static_cast<float>(y - y0);
  const std::uint8_t* r0 = image.ptr<std::uint8_t>(y0) + x0;
  const std::uint8_t* r1 = r0 + image.step[0];
  const float top = r0[0] + fx * (r0[1] - r0[0]);
  const float bottom = r1[0] + fx * (r1[1] - r1[0]);
  return top + fy * (bottom - top);
}

inline bool inside(const cv::Mat& image, double x, double y) {
  return x >= 0 && y >= 0 && x < image.cols - 1 && y < image.rows - 1;
}

}  // namespace

bool AnchorPatch::create(const cv::Mat& image, cv::Point2f at, int side) {
  return capture(image, at, side) && prepare();
}

bool AnchorPatch::capture(const cv::Mat& image, cv::Point2f at, int side) {
  side_ = 0;
  captured_side_ = 0;
  const int h = side / 2;
  const int wide = side + 2;  // one more pixel each side for the central differences
  if (!inside(image, at.x - h - 1, at.y - h - 1) || !inside(image, at.x + h + 1, at.y + h + 1)) return false;
  raw_.resize(static_cast<std::size_t>(wide) * wide);
  if (at.x == std::floor(at.x) && at.y == std::floor(at.y)) {
    // A corner at a pixel (detection): the bilinear weights are 0, so the
    // samples are the pixels themselves.
    const int x0 = static_cast<int>(at.x) - h - 1, y0 = static_cast<int>(at.y) - h - 1;
    for (int y = 0; y < wide; ++y) {
      const std::uint8_t* row = image.ptr<std::uint8_t>(y0 + y) + x0;
      for (int x = 0; x < wide; ++x) raw_[y * wide + x] = row[x];
    }
    captured_side_ = side;
    return true;
  }
  for (int y = -h - 1; y <= h + 1; ++y)
    for (int x = -h - 1; x <= h + 1; ++x)
      raw_[(y + h + 1) * wide + (x + h + 1)] = bilinear(image, at.x + x, at.y + y);
  captured_side_ = side;
  return true;
}

bool AnchorPatch::prepare() {
  if (side_ > 0) return true;
  if (captured_side_ == 0) return false;
  const int side = captured_side_;
  captured_side_ = 0;  // one attempt: an unusable patch stays unusable
  const std::vector<float> raw = std::move(raw_);
  raw_ = {};
  const int h = side / 2;
  const int wide = side + 2;
  const std::size_t n = static_cast<std::size_t>(side) * side;
  std::vector<float> t(n), gx(n), gy(n);
  for (int y = 0; y < side; ++y)
    for (int x = 0; x < side; ++x) {
      const int c = (y + 1) * wide + (x + 1);
      t[y * side + x] = raw[c];
      gx[y * side + x] = 0.5f * (raw[c + 1] - raw[c - 1]);
      gy[y * side + x] = 0.5f * (raw[c + wide] - raw[c - wide]);
    }
  double sum = 0, sum2 = 0;
  for (float s : t) sum += s, sum2 += static_cast<double>(s) * s;
  const double mean = sum / static_cast<double>(n);
  const double var = sum2 / static_cast<double>(n) - mean * mean;
  if (!(var >= 1.0)) return false;  // < 1 grey level of texture
  const double inv_std = 1.0 / std::sqrt(var);
  for (std::size_t i = 0; i < n; ++i) t[i] = static_cast<float>((t[i] - mean) * inv_std);

  // Steepest-descent images of the affine warp p = (a11-1, a21, a12, a22-1,
  // tx, ty) on the normalised template, each made orthogonal to the constant
  // and to the template itself: an offset or gain of the image then drives no
  // warp update, and the fixed point maximises the normalised correlation.
  std::vector<double> sd(6 * n);
  double tt = 0;
  for (float s : t) tt += static_cast<double>(s) * s;
  for (int y = 0; y < side; ++y)
    for (int x = 0; x < side; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * side + x;
      const double ex = gx[i] * inv_std, ey = gy[i] * inv_std;
      const double xr = x - h, yr = y - h;
      double* s = &sd[6 * i];
      s[0] = ex * xr, s[1] = ey * xr, s[2] = ex * yr, s[3] = ey * yr, s[4] = ex, s[5] = ey;
    }
  for (int j = 0; j < 6; ++j) {
    double m = 0, dot = 0;
    for (std::size_t i = 0; i < n; ++i) m += sd[6 * i + j], dot += sd[6 * i + j] * t[i];
    m /= static_cast<double>(n);
    const double c = dot / tt;
    for (std::size_t i = 0; i < n; ++i) sd[6 * i + j] -= m + c * t[i];
  }
  Eigen::Matrix<double, 6, 6> hessian = Eigen::Matrix<double, 6, 6>::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Map<const Eigen::Matrix<double, 6, 1>> s(&sd[6 * i]);
    hessian.selfadjointView<Eigen::Lower>().rankUpdate(s);
  }
  hessian = hessian.selfadjointView<Eigen::Lower>();
  // Relative to the translation block, so the test does not depend on the
  // template's contrast: an edge (one gradient direction) fails here.
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eig(hessian, Eigen::EigenvaluesOnly);
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig_t(hessian.bottomRightCorner<2, 2>(),
                                                             Eigen::EigenvaluesOnly);
  if (eig.info() != Eigen::Success || !(eig_t.eigenvalues()(0) > 1e-3 * eig_t.eigenvalues()(1)) ||
      !(eig.eigenvalues()(0) > 1e-9 * eig.eigenvalues()(5)))
    return false;
  h_inv_ = hessian.inverse();
  template_ = std::move(t);
  sd_.assign(sd.begin(), sd.end());
  side_ = side;
  A_.setIdentity();
  return true;
}

bool AnchorPatch::inside_warp(const cv::Mat& image, const Eigen::Matrix2d& A, const Eigen::Vector2d& t) const {
  // The warped patch is a parallelogram: its four corners inside the image
  // keep every sample inside.
  const int h = side_ / 2;
  for (const int cy : {-h, h})
    for (const int cx : {-h, h}) {
      const Eigen::Vector2d p = A * Eigen::Vector2d(cx, cy) + t;
      if (!inside(image, p.x(), p.y())) return false;
    }
  return true;
}

AnchorPatch::Fit AnchorPatch::align(const cv::Mat& image, cv::Point2f initial, int max_iterations,
                                    double epsilon_px) const {
  Fit fit;
  fit.position = initial;
  if (side_ == 0) return fit;
  Eigen::Matrix2d A = A_;
  Eigen::Vector2d t(initial.x, initial.y);
  const int h = side_ / 2;
  const double n = static_cast<double>(template_.size());
  for (int it = 0; it < max_iterations; ++it) {
    if (!inside_warp(image, A, t)) return fit;
    // One pass over the warped patch I: its sum, sum of squares, correlation
    // with the template and with each steepest-descent image. As those are
    // orthogonal to the constant and to the template, the residual of the
    // normalised patch against the template, (I - mean) / std - T, drives
    // the update through sum(sd * I) / std alone.
    double s1 = 0, s2 = 0, st = 0;
    double b0 = 0, b1 = 0, b2 = 0, b3 = 0, b4 = 0, b5 = 0;
    const float* tp = template_.data();
    const float* sd = sd_.data();
    const Eigen::Vector2d step = A.col(0);
    for (int y = -h; y <= h; ++y) {
      Eigen::Vector2d p = A * Eigen::Vector2d(-h, y) + t;
      for (int x = -h; x <= h; ++x, p += step, ++tp, sd += 6) {
        const double v = bilinear(image, p.x(), p.y());
        s1 += v, s2 += v * v, st += v * *tp;
        b0 += sd[0] * v, b1 += sd[1] * v, b2 += sd[2] * v, b3 += sd[3] * v, b4 += sd[4] * v, b5 += sd[5] * v;
      }
    }
    const double var = s2 / n - (s1 / n) * (s1 / n);
    if (!(var > 0.25)) return fit;  // flat: < 0.5 grey levels of standard deviation
    const double inv_std = 1.0 / std::sqrt(var);
    fit.zncc = st * inv_std / n;  // the template has zero mean and unit variance
    Eigen::Matrix<double, 6, 1> b;
    b << b0, b1, b2, b3, b4, b5;
    const Eigen::Matrix<double, 6, 1> dp = h_inv_ * (b * inv_std);
    // Inverse compositional update: W(x; p) <- W(x; p) o W(x; dp)^-1.
    Eigen::Matrix2d dA;
    dA << 1 + dp(0), dp(2), dp(1), 1 + dp(3);
    if (!(std::fabs(dA.determinant()) > 1e-6)) return fit;
    const Eigen::Matrix2d dA_inv = dA.inverse();
    const Eigen::Vector2d t_new = A * (-dA_inv * Eigen::Vector2d(dp(4), dp(5))) + t;
    const double moved = (t_new - t).norm();
    if (!std::isfinite(moved)) return fit;
    A = A * dA_inv;
    t = t_new;
    fit.iterations = it + 1;
    if (moved < epsilon_px) {
      // The correlation was measured before this last (< epsilon_px) step.
      fit.converged = true;
      break;
    }
  }
  fit.position = cv::Point2f(static_cast<float>(t.x()), static_cast<float>(t.y()));
  fit.A = A;
  return fit;
}

}  // namespace omnislam::tracking
