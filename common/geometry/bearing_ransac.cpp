#include "common/geometry/bearing_ransac.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

namespace omnislam::geometry {
namespace {

using Row9 = Eigen::Matrix<double, 1, 9>;

// f_cur^T E f_prev = row . vec(E) with E stored row-major.
Row9 constraint_row(const Eigen::Vector3d& fp, const Eigen::Vector3d& fc) {
  Row9 r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r[3 * i + j] = fc[i] * fp[j];
  return r;
}

Eigen::Matrix3d solve(const Eigen::Matrix<double, 9, 9>& AtA) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 9, 9>> es(AtA);
  const Eigen::Matrix<double, 9, 1> e = es.eigenvectors().col(0);  // smallest eigenvalue
  Eigen::Matrix3d E;
  E << e[0], e[1], e[2], e[3], e[4], e[5], e[6], e[7], e[8];
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(E, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const double s = 0.5 * (svd.singularValues()[0] + svd.singularValues()[1]);
  E = svd.matrixU() * Eigen::Vector3d(s, s, 0.0).asDiagonal() * svd.matrixV().transpose();
  const double n = E.norm();
  return n > 0 ? Eigen::Matrix3d(E / n) : E;
}

int count_inliers(const Eigen::Matrix3d& E, const std::vector<Eigen::Vector3d>& fp,
                  const std::vector<Eigen::Vector3d>& fc, double threshold,
                  std::vector<std::uint8_t>* inlier) {
  int n = 0;
  if (inlier) inlier->assign(fp.size(), 0);
  for (std::size_t k = 0; k < fp.size(); ++k) {
    if (epipolar_angle(E, fp[k], fc[k]) <= threshold) {
      ++n;
      if (inlier) (*inlier)[k] = 1;
    }
  }
  return n;
}

}  // namespace

Eigen::Matrix3d essential_from_bearings(const std::vector<Eigen::Vector3d>& bearing_prev,
                                        const std::vector<Eigen::Vector3d>& bearing_cur,
                                        const std::vector<int>& indices) {
  Eigen::Matrix<double, 9, 9> AtA = Eigen::Matrix<double, 9, 9>::Zero();
  auto add = [&](int k) {
    const Row9 r = constraint_row(bearing_prev[k], bearing_cur[k]);
    AtA.noalias() += r.transpose() * r;
  };
  if (indices.empty()) {
    for (std::size_t k = 0; k < bearing_prev.size(); ++k) add(static_cast<int>(k));
  } else {
    for (int k : indices) add(k);
  }
  return solve(AtA);
}

double epipolar_angle(const Eigen::Matrix3d& E, const Eigen::Vector3d& fp,
                      const Eigen::Vector3d& fc) {
  const Eigen::Vector3d n_cur = E * fp;                // plane normal in the current frame
  const Eigen::Vector3d n_prev = E.transpose() * fc;   // plane normal in the previous frame
  const double r = fc.dot(n_cur);                      // == fp.dot(n_prev)
  const double a = n_cur.norm(), b = n_prev.norm();
  const double s_cur = a > 1e-12 ? std::min(1.0, std::abs(r) / a) : 0.0;
  const double s_prev = b > 1e-12 ? std::min(1.0, std::abs(r) / b) : 0.0;
  return std::asin(std::max(s_cur, s_prev));
}

BearingRansacResult ransac_essential(const std::vector<Eigen::Vector3d>& fp,
                                     const std::vector<Eigen::Vector3d>& fc,
                                     const BearingRansacOptions& o) {
  BearingRansacResult res;
  const int n = static_cast<int>(std::min(fp.size(), fc.size()));
  if (n < std::max(8, o.min_points)) {
    res.inlier.assign(n, 1);
    res.num_inliers = n;
    return res;
  }
  res.ran = true;
  std::mt19937 rng(o.seed);
  std::uniform_int_distribution<int> pick(0, n - 1);
  std::vector<int> sample(8);
  int best = -1;
  Eigen::Matrix3d best_E = Eigen::Matrix3d::Zero();
  int needed = o.max_iterations;
  int it = 0;
  for (; it < std::min(needed, o.max_iterations); ++it) {
    for (int s = 0; s < 8; ++s) {
      int k;
      do {
        k = pick(rng);
      } while (std::find(sample.begin(), sample.begin() + s, k) != sample.begin() + s);
      sample[s] = k;
    }
    const Eigen::Matrix3d E = essential_from_bearings(fp, fc, sample);
    const int c = count_inliers(E, fp, fc, o.threshold_rad, nullptr);
    if (c > best) {
      best = c;
      best_E = E;
      const double w = static_cast<double>(c) / n;
      const double p_good = std::pow(w, 8);
      if (p_good >= 1.0 - 1e-12) {
        needed = it + 1;
      } else if (p_good > 0) {
        const double k = std::ceil(std::log(1.0 - o.confidence) / std::log1p(-p_good));
        needed = static_cast<int>(std::min<double>(k, o.max_iterations));
      }
    }
  }
  res.iterations = it;
  std::vector<std::uint8_t> inlier;
  best = count_inliers(best_E, fp, fc, o.threshold_rad, &inlier);
  // Refit on the inliers (twice at most); keep a refit only when it does not lose support.
  for (int round = 0; round < 2; ++round) {
    std::vector<int> idx;
    for (int k = 0; k < n; ++k)
      if (inlier[k]) idx.push_back(k);
    if (idx.size() < 8) break;
    const Eigen::Matrix3d E = essential_from_bearings(fp, fc, idx);
    std::vector<std::uint8_t> in2;
    const int c = count_inliers(E, fp, fc, o.threshold_rad, &in2);
    if (c < best) break;
    const bool same = in2 == inlier;
    best = c;
    best_E = E;
    inlier.swap(in2);
    if (same) break;
  }
  res.E_cur_prev = best_E;
  res.inlier = std::move(inlier);
  res.num_inliers = best;
  return res;
}

std::vector<RelativePose> decompose_essential(const Eigen::Matrix3d& E) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(E, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d U = svd.matrixU(), V = svd.matrixV();
  if (U.determinant() < 0) U = -U;
  if (V.determinant() < 0) V = -V;
  Eigen::Matrix3d W;
  W << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  const Eigen::Matrix3d R1 = U * W * V.transpose(), R2 = U * W.transpose() * V.transpose();
  const Eigen::Vector3d t = U.col(2).normalized();
  std::vector<RelativePose> out(4);
  out[0].R_cur_prev = R1, out[0].t_cur_prev = t;
  out[1].R_cur_prev = R1, out[1].t_cur_prev = -t;
  out[2].R_cur_prev = R2, out[2].t_cur_prev = t;
  out[3].R_cur_prev = R2, out[3].t_cur_prev = -t;
  return out;
}

bool ray_depths(const RelativePose& pose, const Eigen::Vector3d& fp, const Eigen::Vector3d& fc, double* s_prev,
                double* s_cur) {
  // s_cur fc - s_prev (R fp) = t, least squares in (s_cur, s_prev).
  Eigen::Matrix<double, 3, 2> A;
  A.col(0) = fc;
  A.col(1) = -(pose.R_cur_prev * fp);
  const Eigen::Matrix2d AtA = A.transpose() * A;
  if (std::abs(AtA.determinant()) < 1e-12) return false;
  const Eigen::Vector2d s = AtA.ldlt().solve(A.transpose() * pose.t_cur_prev);
  *s_cur = s[0];
  *s_prev = s[1];
  return true;
}

RelativePose relative_pose_from_essential(const Eigen::Matrix3d& E, const std::vector<Eigen::Vector3d>& fp,
                                          const std::vector<Eigen::Vector3d>& fc,
                                          const std::vector<std::uint8_t>& inlier) {
  RelativePose best;
  best.num_in_front = -1;
  for (RelativePose cand : decompose_essential(E)) {
    cand.num_in_front = 0;
    for (std::size_t k = 0; k < fp.size(); ++k) {
      if (!inlier.empty() && !inlier[k]) continue;
      double sp = 0, sc = 0;
      if (ray_depths(cand, fp[k], fc[k], &sp, &sc) && sp > 0 && sc > 0) ++cand.num_in_front;
    }
    if (cand.num_in_front > best.num_in_front) best = cand;
  }
  return best;
}

}  // namespace omnislam::geometry
