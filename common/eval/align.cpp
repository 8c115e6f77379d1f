#include "common/eval/align.hpp"

#include <algorithm>
#include <limits>

#include <Eigen/SVD>

namespace omnislam::eval {

const char* to_string(AlignMode mode) {
  switch (mode) {
    case AlignMode::none: return "none";
    case AlignMode::se3: return "se3";
    case AlignMode::sim3: return "sim3";
    case AlignMode::origin: return "origin";
  }
  return "?";
}

Result<AlignMode> parse_align_mode(const std::string& name) {
  for (auto mode : {AlignMode::none, AlignMode::se3, AlignMode::sim3, AlignMode::origin})
    if (name == to_string(mode)) return mode;
  return fail("unknown alignment '" + name + "' (expected none, se3, sim3 or origin)");
}

Eigen::Isometry3d Sim3::apply(const Eigen::Isometry3d& T_est_body) const {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R_ref_est * T_est_body.linear();
  T.translation() = apply(Eigen::Vector3d(T_est_body.translation()));
  return T;
}

Eigen::Matrix4d Sim3::matrix() const {
  Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
  M.topLeftCorner<3, 3>() = scale * R_ref_est;
  M.topRightCorner<3, 1>() = t_ref_est;
  return M;
}

Result<Sim3> umeyama(const std::vector<Eigen::Vector3d>& src, const std::vector<Eigen::Vector3d>& dst,
                     bool with_scale) {
  if (src.size() != dst.size())
    return fail("alignment needs as many estimate as reference points (" + std::to_string(src.size()) +
                " vs " + std::to_string(dst.size()) + ")");
  const std::size_t n = src.size();
  if (n < 3) return fail("alignment needs at least 3 pose pairs, got " + std::to_string(n));

  // Means and centred second moments (Umeyama eqs. 34-38).
  Eigen::Vector3d mean_src = Eigen::Vector3d::Zero(), mean_dst = Eigen::Vector3d::Zero();
  for (std::size_t k = 0; k < n; ++k) {
    mean_src += src[k];
    mean_dst += dst[k];
  }
  mean_src /= static_cast<double>(n);
  mean_dst /= static_cast<double>(n);
  double var_src = 0.0;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();  // (1/n) Σ (dst - μd)(src - μs)ᵀ
  for (std::size_t k = 0; k < n; ++k) {
    const Eigen::Vector3d a = src[k] - mean_src;
    var_src += a.squaredNorm();
    cov += (dst[k] - mean_dst) * a.transpose();
  }
  var_src /= static_cast<double>(n);
  cov /= static_cast<double>(n);

  Eigen::JacobiSVD<Eigen::Matrix3d> svd(cov, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3d d = svd.singularValues();
  const double eps = std::numeric_limits<double>::epsilon() * std::max(1.0, d(0));
  if (d(1) <= eps)
    return fail("alignment is degenerate: the positions lie on a line or a point (rank of the "
                "covariance < 2), rotation undetermined");
  // Reflection guard (eq. 43): S = diag(1, 1, -1) when det(U)det(V) < 0.
  Eigen::Vector3d s(1.0, 1.0, 1.0);
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0.0) s(2) = -1.0;

  Sim3 result;
  result.R_ref_est = svd.matrixU() * s.asDiagonal() * svd.matrixV().transpose();  // eq. 40
  result.scale = with_scale ? d.dot(s) / var_src : 1.0;                           // eq. 42
  result.t_ref_est = mean_dst - result.scale * result.R_ref_est * mean_src;       // eq. 41
  return result;
}

Status check_n_to_align(long n_to_align) {
  if (n_to_align == 0 || n_to_align < -1)
    return fail("n_to_align must be > 0 (or -1 for all), got " + std::to_string(n_to_align));
  return ok_status();
}

Result<Sim3> align_positions(const std::vector<Eigen::Vector3d>& p_ref,
                             const std::vector<Eigen::Vector3d>& p_est, AlignMode mode, long n_to_align) {
  if (mode == AlignMode::none) return Sim3{};
  if (mode == AlignMode::origin) return fail("origin alignment needs poses, not positions (align_origin)");
  if (Status s = check_n_to_align(n_to_align); !s) return s.error();
  std::size_t n = p_est.size();
  if (n_to_align > 0) {
    if (static_cast<std::size_t>(n_to_align) > p_est.size())
      return fail("n_to_align is " + std::to_string(n_to_align) + " but only " +
                  std::to_string(p_est.size()) + " poses were matched");
    n = static_cast<std::size_t>(n_to_align);
  }
  const std::vector<Eigen::Vector3d> src(p_est.begin(), p_est.begin() + static_cast<long>(n));
  const std::vector<Eigen::Vector3d> dst(p_ref.begin(), p_ref.begin() + static_cast<long>(std::min(n, p_ref.size())));
  return umeyama(src, dst, mode == AlignMode::sim3);
}

}  // namespace omnislam::eval

namespace omnislam::eval {

Sim3 align_origin(const Eigen::Isometry3d& T_world_ref_0, const Eigen::Isometry3d& T_world_est_0) {
  Sim3 a;
  a.R_ref_est = T_world_ref_0.linear() * T_world_est_0.linear().transpose();
  a.t_ref_est = T_world_ref_0.translation() - a.R_ref_est * T_world_est_0.translation();
  a.scale = 1.0;
  return a;
}

}  // namespace omnislam::eval
