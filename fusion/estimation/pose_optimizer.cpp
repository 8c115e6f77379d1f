#include "fusion/estimation/pose_optimizer.hpp"

#include <cmath>
#include <memory>

#include <Eigen/Eigenvalues>

#include <ceres/loss_function.h>
#include <ceres/problem.h>
#include <ceres/solver.h>

#include "fusion/estimation/sphere_cost.hpp"

namespace omnislam::estimation {

const char* to_string(CentreModel model) {
  return model == CentreModel::multi_centre ? "multi_centre" : "single_centre";
}
const char* to_string(LossType loss) {
  switch (loss) {
    case LossType::none: return "none";
    case LossType::huber: return "huber";
    case LossType::cauchy: return "cauchy";
  }
  return "?";
}
Result<CentreModel> parse_centre_model(const std::string& name) {
  if (name == "multi_centre") return CentreModel::multi_centre;
  if (name == "single_centre") return CentreModel::single_centre;
  return fail("centre_model: '" + name + "' is not one of multi_centre, single_centre");
}
Result<LossType> parse_loss_type(const std::string& name) {
  if (name == "none") return LossType::none;
  if (name == "huber") return LossType::huber;
  if (name == "cauchy") return LossType::cauchy;
  return fail("loss: '" + name + "' is not one of none, huber, cauchy");
}

namespace {
bool positive_finite(double v) { return std::isfinite(v) && v > 0.0; }
}  // namespace

Status PoseOptimizerOptions::validate() const {
  const std::string p = "pose_optimizer.";
  if (!positive_finite(bearing_sigma_rad)) return fail(p + "bearing_sigma_rad: must be finite and > 0");
  if (!positive_finite(loss_scale_rad)) return fail(p + "loss_scale_rad: must be finite and > 0");
  if (!positive_finite(inlier_threshold_rad) || inlier_threshold_rad >= M_PI)
    return fail(p + "inlier_threshold_rad: must be in (0, pi)");
  if (max_iterations < 1) return fail(p + "max_iterations: must be >= 1");
  if (!positive_finite(function_tolerance)) return fail(p + "function_tolerance: must be > 0");
  if (!positive_finite(parameter_tolerance)) return fail(p + "parameter_tolerance: must be > 0");
  if (min_inliers < 3) return fail(p + "min_inliers: must be >= 3");
  return ok_status();
}

namespace {

ceres::CostFunction* make_cost(const BearingObservation& o, const Eigen::Isometry3d& T_rig_cam,
                               const PoseOptimizerOptions& opt) {
  const double sigma = opt.bearing_sigma_rad / std::sqrt(o.weight);
  if (opt.centre_model == CentreModel::multi_centre) {
    if (opt.tangent_residual && opt.analytic_jacobian)
      return MultiCentreTangentCost::Create(o.bearing_cam, T_rig_cam, o.p_world, sigma);
    if (opt.tangent_residual) return MultiCentreSphereCost<2>::Create(o.bearing_cam, T_rig_cam, o.p_world, sigma);
    return MultiCentreSphereCost<3>::Create(o.bearing_cam, T_rig_cam, o.p_world, sigma);
  }
  if (opt.tangent_residual) return SingleCentreSphereCost<2>::Create(o.bearing_cam, T_rig_cam, o.p_world, sigma);
  return SingleCentreSphereCost<3>::Create(o.bearing_cam, T_rig_cam, o.p_world, sigma);
}

std::unique_ptr<ceres::LossFunction> make_loss(const PoseOptimizerOptions& opt) {
  const double a = opt.loss_scale_rad / opt.bearing_sigma_rad;  // whitened units
  switch (opt.loss) {
    case LossType::none: return nullptr;
    case LossType::huber: return std::make_unique<ceres::HuberLoss>(a);
    case LossType::cauchy: return std::make_unique<ceres::CauchyLoss>(a);
  }
  return nullptr;
}

/// The model's own angular error: multi-centre from the camera centre,
/// single-centre from the rig origin.
double model_error_rad(const BearingObservation& o, const Eigen::Isometry3d& T_rig_cam,
                       const Eigen::Isometry3d& T_world_rig, CentreModel model) {
  if (model == CentreModel::multi_centre) {
    const Eigen::Vector3d p_cam = (T_world_rig * T_rig_cam).inverse() * o.p_world;
    return angle_between(o.bearing_cam, p_cam);
  }
  const Eigen::Vector3d p_rig = T_world_rig.inverse() * o.p_world;
  return angle_between(T_rig_cam.linear() * o.bearing_cam, p_rig);
}

}  // namespace

Result<PoseEstimate> optimize_pose(const std::vector<BearingObservation>& observations,
                                   const RigExtrinsics& T_rig_cam,
                                   const Eigen::Isometry3d& T_world_rig_init,
                                   const PoseOptimizerOptions& options) {
  if (Status s = options.validate(); !s) return s.error();
  if (Status s = validate_observations(observations, T_rig_cam); !s) return s.error();
  if (!T_world_rig_init.matrix().allFinite()) return fail("T_world_rig_init: must be finite");
  const std::size_t n = observations.size();
  if (n < static_cast<std::size_t>(options.min_inliers))
    return fail("observations: " + std::to_string(n) + " given, pose_optimizer.min_inliers is " +
                std::to_string(options.min_inliers));

  std::vector<std::unique_ptr<ceres::CostFunction>> costs;
  costs.reserve(n);
  for (const BearingObservation& o : observations)
    costs.emplace_back(make_cost(o, T_rig_cam[o.camera_index], options));
  const std::unique_ptr<ceres::LossFunction> loss = make_loss(options);
  PoseManifold manifold;

  double block[7];
  pose_to_block(T_world_rig_init, block);

  PoseEstimate est;
  auto solve = [&](const std::vector<std::uint8_t>* mask, bool first) {
    ceres::Problem::Options po;
    po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    po.enable_fast_removal = false;
    ceres::Problem problem(po);
    problem.AddParameterBlock(block, 7, &manifold);
    for (std::size_t i = 0; i < n; ++i)
      if (!mask || (*mask)[i]) problem.AddResidualBlock(costs[i].get(), loss.get(), block);
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::DENSE_QR;
    so.max_num_iterations = options.max_iterations;
    so.function_tolerance = options.function_tolerance;
    so.parameter_tolerance = options.parameter_tolerance;
    so.gradient_tolerance = 1e-12;
    so.num_threads = 1;
    so.logging_type = ceres::SILENT;
    so.minimizer_progress_to_stdout = false;
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    if (first) est.initial_cost = summary.initial_cost;
    est.final_cost = summary.final_cost;
    est.iterations += summary.num_successful_steps + summary.num_unsuccessful_steps;
    est.converged = summary.termination_type == ceres::CONVERGENCE;
  };

  auto classify = [&]() {
    const Eigen::Isometry3d T = block_to_pose(block);
    est.inlier.assign(n, 0);
    est.error_rad.assign(n, 0.0);
    est.num_inliers = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const BearingObservation& o = observations[i];
      est.error_rad[i] = model_error_rad(o, T_rig_cam[o.camera_index], T, options.centre_model);
      if (est.error_rad[i] <= options.inlier_threshold_rad) {
        est.inlier[i] = 1;
        ++est.num_inliers;
      }
    }
  };

  solve(nullptr, true);
  classify();
  if (options.refine_on_inliers && est.num_inliers >= static_cast<std::size_t>(options.min_inliers) &&
      est.num_inliers < n) {
    const std::vector<std::uint8_t> mask = est.inlier;
    solve(&mask, false);
    classify();
  }
  est.T_world_rig = block_to_pose(block);
  if (est.num_inliers < static_cast<std::size_t>(options.min_inliers))
    return fail("pose_optimizer: only " + std::to_string(est.num_inliers) + " inliers of " +
                std::to_string(n) + " observations (min_inliers " + std::to_string(options.min_inliers) +
                ")");

  // Covariance: Gauss-Newton information of the whitened inlier residuals
  // (no robust loss) w.r.t. the right perturbation delta. Chain rule:
  // d r / d delta = (d r / d block) (d block / d tangent) (d tangent / d delta).
  Eigen::Matrix<double, 7, 6, Eigen::RowMajor> J_plus;
  manifold.PlusJacobian(block, J_plus.data());
  const Matrix6d B = tangent_from_right_delta(est.T_world_rig);
  const Eigen::Matrix<double, 7, 6> J_block_delta = J_plus * B;
  Matrix6d H = Matrix6d::Zero();
  const double* params[1] = {block};
  for (std::size_t i = 0; i < n; ++i) {
    if (!est.inlier[i]) continue;
    const int m = costs[i]->num_residuals();
    Eigen::Matrix<double, 3, 1> r;
    Eigen::Matrix<double, 3, 7, Eigen::RowMajor> J;
    double* jac[1] = {J.data()};
    costs[i]->Evaluate(params, r.data(), jac);
    const Eigen::MatrixXd Jd = J.topRows(m) * J_block_delta;
    H += Jd.transpose() * Jd;
  }
  Eigen::SelfAdjointEigenSolver<Matrix6d> eig(H);
  if (eig.info() != Eigen::Success || !(eig.eigenvalues()(0) > 1e-12 * eig.eigenvalues()(5)))
    return fail("pose_optimizer: the information matrix is singular (degenerate geometry)");
  est.covariance = eig.eigenvectors() * eig.eigenvalues().cwiseInverse().asDiagonal() *
                   eig.eigenvectors().transpose();
  return est;
}

}  // namespace omnislam::estimation
