#include "fusion/depth/plane_fit.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include <Eigen/Eigenvalues>

namespace omnislam::depth {
namespace {

constexpr double kScaleFloor = 0.002;  // [m]
constexpr int kIterations = 3;

/// Weighted PCA (one pass over the points, moments about the first point so
/// that ranges of tens of metres lose no precision); false when the total
/// weight is ~0.
bool pca(const std::vector<Eigen::Vector3d>& p, const std::vector<double>& w, PlaneFit* f) {
  const Eigen::Vector3d o = p[0];
  double sw = 0;
  Eigen::Vector3d s1 = Eigen::Vector3d::Zero();
  Eigen::Matrix3d s2 = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (w[i] == 0) continue;
    const Eigen::Vector3d d = p[i] - o;
    sw += w[i];
    s1 += w[i] * d;
    s2.noalias() += (w[i] * d) * d.transpose();
  }
  if (!(sw > 1e-12)) return false;
  const Eigen::Vector3d m = s1 / sw;
  const Eigen::Matrix3d C = s2 / sw - m * m.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
  es.computeDirect(C);
  f->centroid = o + m;
  f->axes = es.eigenvectors();
  f->variance = es.eigenvalues().cwiseMax(0.0);
  f->normal = f->axes.col(0).normalized();
  return true;
}

/// Median of v (reorders v).
double median_inplace(std::vector<double>& v) {
  if (v.empty()) return 0;
  const std::size_t m = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + m, v.end());
  return v[m];
}

}  // namespace

bool fit_plane_robust(const std::vector<Eigen::Vector3d>& points, const std::vector<std::uint8_t>& seed,
                      PlaneFit* fit) {
  const std::size_t n = points.size();
  if (n < 3) return false;
  // Scratch reused between calls (one per thread): no allocation per feature.
  thread_local std::vector<double> w, r, kept;
  w.assign(n, 1.0);
  r.resize(n);
  int seeds = 0;
  if (seed.size() == n) {
    for (std::size_t i = 0; i < n; ++i) seeds += (w[i] = seed[i] ? 1.0 : 0.0) > 0;
    if (seeds < 3) std::fill(w.begin(), w.end(), 1.0);
  }
  PlaneFit f;
  if (!pca(points, w, &f)) return false;
  // Seeds on one line (one beam) do not define a plane: start from all points.
  if (seeds >= 3 && std::sqrt(f.variance(1)) < 0.2 * std::sqrt(f.variance(2))) {
    std::fill(w.begin(), w.end(), 1.0);
    if (!pca(points, w, &f)) return false;
  }
  auto residuals = [&] {
    for (std::size_t i = 0; i < n; ++i) r[i] = std::abs(f.normal.dot(points[i] - f.centroid));
  };
  // The scale comes from the points that carry weight (the seeds first), so
  // a second surface in the neighbourhood does not inflate it.
  auto robust_scale = [&] {
    kept.clear();
    for (std::size_t i = 0; i < n; ++i)
      if (w[i] >= 0.5) kept.push_back(r[i]);
    if (kept.empty()) kept.assign(r.begin(), r.begin() + n);
    return std::max(kScaleFloor, 1.4826 * median_inplace(kept));
  };
  double scale = kScaleFloor;
  for (int it = 0; it < kIterations; ++it) {
    residuals();
    scale = robust_scale();
    const double c = 2.385 * scale;  // Cauchy constant (95 % efficiency)
    for (std::size_t i = 0; i < n; ++i) w[i] = 1.0 / (1.0 + (r[i] / c) * (r[i] / c));
    const Eigen::Vector3d n0 = f.normal, c0 = f.centroid;
    if (!pca(points, w, &f)) return false;
    // Converged (the plane moved < 0.2 mm along its normal and < 1 mrad): stop early.
    if (std::abs(f.normal.dot(n0)) > 1.0 - 5e-7 && std::abs(f.normal.dot(f.centroid - c0)) < 2e-4) break;
  }
  residuals();
  scale = robust_scale();
  for (std::size_t i = 0; i < n; ++i) w[i] = r[i] <= 3.0 * scale ? 1.0 : 0.0;
  int inliers = 0;
  for (double wi : w) inliers += wi > 0;
  if (inliers < 3) return false;
  if (!pca(points, w, &f)) return false;
  double ss = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (w[i] == 0) continue;
    const double d = f.normal.dot(points[i] - f.centroid);
    ss += d * d;
  }
  f.inliers = inliers;
  f.inlier.resize(n);
  for (std::size_t i = 0; i < n; ++i) f.inlier[i] = w[i] > 0;
  f.rms_m = std::sqrt(ss / inliers);
  f.sigma_res_m = inliers > 3 ? std::sqrt(ss / (inliers - 3)) : f.rms_m;
  // On a line (one beam), or a line plus a stray point or two: the plane's
  // tilt about the line is then not measured. Require >= 2 inliers on each
  // side of the principal line, beyond half the in-plane width.
  int side_pos = 0, side_neg = 0;
  const double half_width = 0.5 * std::sqrt(f.variance(1));
  for (std::size_t i = 0; i < n; ++i) {
    if (w[i] == 0) continue;
    const double o = f.axes.col(1).dot(points[i] - f.centroid);
    side_pos += o > half_width;
    side_neg += o < -half_width;
  }
  f.collinear = std::sqrt(f.variance(1)) < PlaneFit::kLineRatio * std::sqrt(f.variance(2)) || side_pos < 2 ||
                side_neg < 2;
  *fit = std::move(f);
  return true;
}

RayHit intersect(const PlaneFit& fit, const Eigen::Vector3d& bearing, double range_noise_floor_m,
                 double bearing_sigma_rad) {
  RayHit h;
  const double nb = fit.normal.dot(bearing);
  h.cos_incidence = std::abs(nb);
  if (h.cos_incidence < 1e-9) return h;
  h.range_m = fit.normal.dot(fit.centroid) / nb;
  const Eigen::Vector3d d = h.range_m * bearing - fit.centroid;
  const double n = std::max(1, fit.inliers);
  double var_plane = 1.0 / n;
  for (int k = 1; k < 3; ++k) {
    const double dk = fit.axes.col(k).dot(d);
    var_plane += dk * dk / (n * std::max(fit.variance(k), 1e-12));
  }
  var_plane *= fit.sigma_res_m * fit.sigma_res_m;
  const double c2 = h.cos_incidence * h.cos_incidence;
  const double tan_a = std::sqrt(std::max(0.0, 1.0 - c2)) / h.cos_incidence;
  const double bearing_term = std::abs(h.range_m) * tan_a * bearing_sigma_rad;
  h.sigma_m = std::sqrt((var_plane + range_noise_floor_m * range_noise_floor_m) / c2 +
                        bearing_term * bearing_term);
  return h;
}

}  // namespace omnislam::depth
