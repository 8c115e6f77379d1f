#include "fusion/estimation/triangulation.hpp"

#include <cmath>

#include <Eigen/Cholesky>

#include "fusion/estimation/se3.hpp"

namespace omnislam::estimation {

const char* to_string(TriangulationFailure failure) {
  switch (failure) {
    case TriangulationFailure::none: return "none";
    case TriangulationFailure::too_few_views: return "too_few_views";
    case TriangulationFailure::invalid_input: return "invalid_input";
    case TriangulationFailure::low_parallax: return "low_parallax";
    case TriangulationFailure::behind_camera: return "behind_camera";
    case TriangulationFailure::too_far: return "too_far";
    case TriangulationFailure::large_error: return "large_error";
  }
  return "?";
}

Status TriangulationOptions::validate() const {
  const std::string p = "triangulation.";
  auto pos = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!pos(bearing_sigma_rad)) return fail(p + "bearing_sigma_rad: must be finite and > 0");
  if (!pos(min_parallax_rad) || min_parallax_rad >= M_PI) return fail(p + "min_parallax_rad: must be in (0, pi)");
  if (!pos(max_error_rad)) return fail(p + "max_error_rad: must be finite and > 0");
  if (!pos(max_distance_m)) return fail(p + "max_distance_m: must be finite and > 0");
  if (max_iterations < 0) return fail(p + "max_iterations: must be >= 0");
  return ok_status();
}

Eigen::Vector3d triangulate_midpoint(const std::vector<TriangulationView>& views) {
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
  for (const TriangulationView& v : views) {
    const Eigen::Vector3d d = v.T_world_cam.linear() * v.bearing_cam;
    const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - d * d.transpose();
    A += P;
    rhs += P * v.T_world_cam.translation();
  }
  return A.ldlt().solve(rhs);
}

namespace {

TriangulatedPoint failed(TriangulationFailure f, std::string reason) {
  TriangulatedPoint p;
  p.failure = f;
  p.reason = std::move(reason);
  return p;
}

}  // namespace

TriangulatedPoint triangulate(const std::vector<TriangulationView>& views,
                              const TriangulationOptions& opt) {
  bool has_range = false;
  for (std::size_t i = 0; i < views.size(); ++i) {
    const TriangulationView& v = views[i];
    const std::string w = "views[" + std::to_string(i) + "]";
    if (!v.T_world_cam.matrix().allFinite() || !v.bearing_cam.allFinite() ||
        std::abs(v.bearing_cam.norm() - 1.0) > 1e-3)
      return failed(TriangulationFailure::invalid_input, w + ": pose and unit bearing must be finite");
    if (v.range_m) {
      if (!(std::isfinite(*v.range_m) && *v.range_m > 0.0 && std::isfinite(v.range_sigma_m) &&
            v.range_sigma_m > 0.0))
        return failed(TriangulationFailure::invalid_input, w + ": range_m and range_sigma_m must be finite and > 0");
      has_range = true;
    }
  }
  if (views.empty() || (views.size() < 2 && !has_range))
    return failed(TriangulationFailure::too_few_views,
                  std::to_string(views.size()) + " view(s) and no range: need 2 views or a range");

  // Largest angle between two ray directions (the parallax at infinity; at
  // the point it is recomputed below).
  std::vector<Eigen::Vector3d> d(views.size()), c(views.size());
  for (std::size_t i = 0; i < views.size(); ++i) {
    d[i] = views[i].T_world_cam.linear() * views[i].bearing_cam;
    c[i] = views[i].T_world_cam.translation();
  }

  // Initial point: mid-point, or with ranges the range-weighted mean of c + r d
  // when the rays are (nearly) parallel.
  Eigen::Vector3d X;
  double max_dir_angle = 0.0;
  for (std::size_t i = 0; i < d.size(); ++i)
    for (std::size_t j = i + 1; j < d.size(); ++j) max_dir_angle = std::max(max_dir_angle, angle_between(d[i], d[j]));
  if (has_range && (views.size() < 2 || max_dir_angle < opt.min_parallax_rad)) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    double wsum = 0.0;
    for (std::size_t i = 0; i < views.size(); ++i)
      if (views[i].range_m) {
        const double w = 1.0 / (views[i].range_sigma_m * views[i].range_sigma_m);
        sum += w * (c[i] + *views[i].range_m * d[i]);
        wsum += w;
      }
    X = sum / wsum;
  } else {
    if (max_dir_angle < 1e-9)
      return failed(TriangulationFailure::low_parallax, "all rays are parallel");
    X = triangulate_midpoint(views);
  }

  // Gauss-Newton on whitened residuals: tangent angular (2 per view) and ranges.
  const double inv_sb = 1.0 / opt.bearing_sigma_rad;
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  auto build = [&](const Eigen::Vector3d& Xc, Eigen::Vector3d* g) {
    H.setZero();
    g->setZero();
    double cost = 0.0;
    for (std::size_t i = 0; i < views.size(); ++i) {
      const Eigen::Vector3d r = Xc - c[i];
      const double n = r.norm();
      if (!(n > 0.0)) continue;
      const Eigen::Vector3d u = r / n;
      // Residual: E^T u (small-angle tangent), d u / d X = (I - u uᵀ) / n.
      const Eigen::Matrix<double, 3, 2> E = tangent_basis(d[i]);
      const Eigen::Vector2d e = inv_sb * E.transpose() * u;
      const Eigen::Matrix<double, 2, 3> J =
          inv_sb * E.transpose() * (Eigen::Matrix3d::Identity() - u * u.transpose()) / n;
      H += J.transpose() * J;
      *g += J.transpose() * e;
      cost += e.squaredNorm();
      if (views[i].range_m) {
        const double s = 1.0 / views[i].range_sigma_m;
        const double er = s * (n - *views[i].range_m);
        const Eigen::Matrix<double, 1, 3> Jr = s * u.transpose();
        H += Jr.transpose() * Jr;
        *g += Jr.transpose() * er;
        cost += er * er;
      }
    }
    return cost;
  };
  Eigen::Vector3d g;
  double cost = build(X, &g);
  for (int it = 0; it < opt.max_iterations; ++it) {
    const Eigen::Vector3d step = -H.ldlt().solve(g);
    if (!step.allFinite()) break;
    const Eigen::Vector3d Xn = X + step;
    Eigen::Vector3d gn;
    const Eigen::Matrix3d H_old = H;
    const double cn = build(Xn, &gn);
    if (!(cn <= cost)) {  // no decrease: keep X (and its H)
      H = H_old;
      break;
    }
    X = Xn;
    g = gn;
    const double rel = (cost - cn) / std::max(cost, 1e-30);
    cost = cn;
    if (step.norm() < 1e-10 * std::max(1.0, X.norm()) || rel < 1e-12) break;
  }
  build(X, &g);

  TriangulatedPoint out;
  out.p_world = X;
  const Eigen::LDLT<Eigen::Matrix3d> ldlt(H);
  out.covariance = ldlt.solve(Eigen::Matrix3d::Identity());
  for (std::size_t i = 0; i < views.size(); ++i) {
    const Eigen::Vector3d r = X - c[i];
    if (!(r.dot(d[i]) > 0.0))
      return failed(TriangulationFailure::behind_camera, "the point is behind view " + std::to_string(i));
    if (r.norm() > opt.max_distance_m)
      return failed(TriangulationFailure::too_far, "the point is " + std::to_string(r.norm()) +
                                                       " m from view " + std::to_string(i) +
                                                       " (max_distance_m " + std::to_string(opt.max_distance_m) + ")");
    out.max_error_rad = std::max(out.max_error_rad, angle_between(r, d[i]));
    for (std::size_t j = i + 1; j < views.size(); ++j)
      out.parallax_rad = std::max(out.parallax_rad, angle_between(X - c[i], X - c[j]));
  }
  if (!has_range && out.parallax_rad < opt.min_parallax_rad)
    return failed(TriangulationFailure::low_parallax,
                  "parallax " + std::to_string(out.parallax_rad * 180.0 / M_PI) + " deg < min_parallax_rad " +
                      std::to_string(opt.min_parallax_rad * 180.0 / M_PI) + " deg");
  if (out.max_error_rad > opt.max_error_rad)
    return failed(TriangulationFailure::large_error,
                  "a ray is " + std::to_string(out.max_error_rad) + " rad off the point (max_error_rad " +
                      std::to_string(opt.max_error_rad) + ")");
  return out;
}

}  // namespace omnislam::estimation
