#include "fusion/estimation/extrinsics_refinement.hpp"

#include <cmath>
#include <limits>

#include <fmt/format.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "fusion/estimation/se3.hpp"

namespace omnislam::estimation {

Status ExtrinsicsRefinementOptions::validate() const {
  const std::string p = "extrinsics_refinement.";
  auto pos = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!pos(prior_sigma_rad)) return fail(p + "prior_sigma_rad: must be finite and > 0");
  if (!pos(gauge_sigma_rad)) return fail(p + "gauge_sigma_rad: must be finite and > 0");
  if (!pos(max_sigma_rad)) return fail(p + "max_sigma_rad: must be finite and > 0");
  if (min_frames < 1) return fail(p + "min_frames: must be >= 1");
  if (!pos(huber_sigmas)) return fail(p + "huber_sigmas: must be finite and > 0");
  if (!pos(max_correction_rad)) return fail(p + "max_correction_rad: must be finite and > 0");
  return ok_status();
}

ExtrinsicsRefiner::ExtrinsicsRefiner(const RigExtrinsics& T_rig_cam_file, const ExtrinsicsRefinementOptions& options,
                                     double bearing_sigma_rad)
    : options_(options), sigma_(bearing_sigma_rad), file_(T_rig_cam_file), current_(T_rig_cam_file) {
  const Eigen::Index n = 3 * static_cast<Eigen::Index>(file_.size());
  eps_ = Eigen::VectorXd::Zero(n);
  info_ = Eigen::MatrixXd::Zero(n, n);
  rhs_ = Eigen::VectorXd::Zero(n);
  applied_.assign(file_.size(), 0);
}

void ExtrinsicsRefiner::add_frame(const std::vector<RefinementObservation>& obs, const Eigen::Isometry3d& T_world_rig) {
  if (!enabled() || obs.size() < 10) return;
  const Eigen::Index ne = eps_.size();
  const Eigen::Index n = 6 + ne;
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n, n);
  Eigen::VectorXd g = Eigen::VectorXd::Zero(n);
  const Eigen::Matrix3d R_rig_world = T_world_rig.linear().transpose();
  const double huber = options_.huber_sigmas;
  Eigen::MatrixXd J(2, n), JtW(n, 2);
  for (const RefinementObservation& ob : obs) {
    const PointOrigin& o = ob.origin;
    const Eigen::Index b = 3 * static_cast<Eigen::Index>(ob.camera_index);
    const Eigen::Index a = 3 * static_cast<Eigen::Index>(o.camera);
    // The point at the current linearisation: turned about the origin
    // centre by the origin camera's correction since it was made.
    const Eigen::Vector3d turn = o.R_world_rig * (eps_.segment<3>(a) - o.eps);
    const Eigen::Vector3d p = o.c_world + so3_exp(turn) * (o.p_world - o.c_world);
    const Eigen::Isometry3d& T_rig_cam = current_[ob.camera_index];
    const Eigen::Vector3d q = R_rig_world * (p - T_world_rig.translation());  // rig frame
    const Eigen::Vector3d w = q - T_rig_cam.translation();
    const Eigen::Matrix3d R_cam_rig = T_rig_cam.linear().transpose();
    const Eigen::Vector3d v = R_cam_rig * w;
    const double range = v.norm();
    if (!(range > 1e-6)) continue;
    const Eigen::Vector3d u = v / range;
    const Eigen::Matrix<double, 3, 2> E = tangent_basis(ob.bearing_cam);
    const Eigen::Vector2d r = E.transpose() * (u - ob.bearing_cam) / sigma_;
    // d r / d v, whitened.
    const Eigen::Matrix<double, 2, 3> D =
        E.transpose() * (Eigen::Matrix3d::Identity() - u * u.transpose()) / (range * sigma_);
    J.setZero();
    // Pose, right perturbation (rho, phi): q' = q - rho - phi x q.
    J.block<2, 3>(0, 0) = -D * R_cam_rig;
    J.block<2, 3>(0, 3) = D * R_cam_rig * skew(q);
    // Observing camera: R_rig_cam = Exp(d) R_lin -> v = R_lin^T (w + w x d).
    J.block<2, 3>(0, 6 + b) += D * R_cam_rig * skew(w);
    // Origin camera: the point turns about the origin centre, dp = (R0 d) x (p - c0).
    J.block<2, 3>(0, 6 + a) +=
        D * R_cam_rig * R_rig_world * (-skew(p - o.c_world)) * o.R_world_rig;
    // The point's own error, marginalised: along the origin ray its range's
    // sigma, across it the origin bearing's (range x bearing sigma; seen
    // from afar it moves the bearing as much as the observation's noise,
    // and through parallax it would pass for a rotation). Covariance of the
    // whitened residual: I + j_d s_d^2 j_d^T + J_t s_t^2 J_t^T.
    const Eigen::Vector3d along = p - o.c_world;
    const double range0 = along.norm();
    const Eigen::Vector3d ray = along / range0;
    const Eigen::Matrix<double, 2, 3> D_world = D * R_cam_rig * R_rig_world;
    const Eigen::Vector2d jd = D_world * ray;
    const Eigen::Matrix2d jt = D_world * tangent_basis(ray);
    const double s_t = range0 * sigma_;
    const Eigen::Matrix2d W = (Eigen::Matrix2d::Identity() + o.range_sigma_m * o.range_sigma_m * jd * jd.transpose() +
                               s_t * s_t * jt * jt.transpose())
                                  .inverse();
    const double e = std::sqrt(r.dot(W * r));
    const double weight = e <= huber ? 1.0 : huber / e;
    // Absolute form: J (x - x_lin) + r = 0, x_lin = (0 pose, eps).
    const Eigen::Vector2d y = J.rightCols(ne) * eps_ - r;
    JtW.noalias() = weight * J.transpose() * W;
    H.noalias() += JtW * J;
    g.noalias() += JtW * y;
  }
  const Eigen::Matrix<double, 6, 6> Hpp = H.topLeftCorner<6, 6>();
  const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(Hpp);
  if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 0.0)) return;
  const Eigen::MatrixXd Hpe = H.topRightCorner(6, ne);
  const Eigen::MatrixXd K = ldlt.solve(Hpe);  // Hpp^-1 Hpe
  info_.noalias() += H.bottomRightCorner(ne, ne) - Hpe.transpose() * K;
  rhs_.noalias() += g.tail(ne) - K.transpose() * g.head<6>();
  ++frames_;
}

double ExtrinsicsRefiner::sigma_rad(std::size_t camera) const {
  // The camera's marginal information (the other cameras with the prior
  // and gauge marginalised would hide the data's weakness: data alone).
  const Eigen::Index c = 3 * static_cast<Eigen::Index>(camera);
  const Eigen::Matrix3d block = info_.block<3, 3>(c, c);
  const double lmin = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(block).eigenvalues()(0);
  return lmin > 0.0 ? 1.0 / std::sqrt(lmin) : std::numeric_limits<double>::infinity();
}

bool ExtrinsicsRefiner::update() {
  note_.clear();
  if (!enabled() || frames_ < options_.min_frames) {
    note_ = "waiting for " + std::to_string(options_.min_frames) + " frames";
    return false;
  }
  const Eigen::Index ne = eps_.size();
  const std::size_t cams = file_.size();
  Eigen::MatrixXd A = info_;
  A.diagonal().array() += 1.0 / (options_.prior_sigma_rad * options_.prior_sigma_rad);
  // Gauge: the mean correction of the observable cameras is held at zero,
  // (1/n sum eps_c)^2 / sigma_g^2 (a camera without information would
  // otherwise let the others turn together against its prior).
  std::vector<std::size_t> observable;
  for (std::size_t c = 0; c < cams; ++c)
    if (sigma_rad(c) <= options_.max_sigma_rad) observable.push_back(c);
  if (observable.empty()) {
    note_ = "no camera observable enough yet";
    return false;
  }
  Eigen::MatrixXd S = Eigen::MatrixXd::Zero(3, ne);
  for (std::size_t c : observable) S.block<3, 3>(0, 3 * static_cast<Eigen::Index>(c)).setIdentity();
  S /= static_cast<double>(observable.size());
  A.noalias() += S.transpose() * S / (options_.gauge_sigma_rad * options_.gauge_sigma_rad);
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(A);
  if (ldlt.info() != Eigen::Success) {
    note_ = "the information matrix is not positive definite";
    return false;
  }
  const Eigen::VectorXd x = ldlt.solve(rhs_);
  if (!x.allFinite()) {
    note_ = "the solution is not finite";
    return false;
  }
  double largest = 0.0;
  for (std::size_t c = 0; c < cams; ++c) largest = std::max(largest, x.segment<3>(3 * static_cast<Eigen::Index>(c)).norm());
  if (largest > options_.max_correction_rad) {
    note_ = "a correction of " + std::to_string(largest) + " rad exceeds max_correction_rad";
    return false;
  }
  bool changed = false;
  for (std::size_t c : observable) {
    const Eigen::Index i = 3 * static_cast<Eigen::Index>(c);
    eps_.segment<3>(i) = x.segment<3>(i);
    current_[c].linear() = so3_exp(eps_.segment<3>(i)) * file_[c].linear();
    applied_[c] = 1;
    changed = true;
  }
  return changed;
}

std::string ExtrinsicsRefiner::summary() const {
  if (!enabled()) return "off";
  constexpr double deg = 180.0 / M_PI;
  std::string s = fmt::format("{} frames;", frames_);
  for (std::size_t c = 0; c < file_.size(); ++c) {
    const Eigen::Vector3d e = correction(c) * deg;
    if (applied(c))
      s += fmt::format(" cam{} {:.3f} deg ({:+.3f} {:+.3f} {:+.3f}, sigma {:.4f} deg)", c, e.norm(), e.x(), e.y(),
                       e.z(), sigma_rad(c) * deg);
    else
      s += fmt::format(" cam{} not observed", c);
    if (c + 1 < file_.size()) s += ",";
  }
  return s;
}

}  // namespace omnislam::estimation
