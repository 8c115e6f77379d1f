#include "fusion/estimation/local_ba.hpp"

#include <array>
#include <cmath>
#include <memory>
#include <string>

#include <ceres/loss_function.h>
#include <ceres/problem.h>
#include <ceres/solver.h>

#include "fusion/estimation/sphere_cost.hpp"

namespace omnislam::estimation {

Status LocalBaOptions::validate() const {
  const std::string p = "local_ba.";
  auto pos = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!pos(bearing_sigma_rad)) return fail(p + "bearing_sigma_rad: must be finite and > 0");
  if (!pos(loss_scale_rad)) return fail(p + "loss_scale_rad: must be finite and > 0");
  if (max_iterations < 1) return fail(p + "max_iterations: must be >= 1");
  if (!pos(function_tolerance)) return fail(p + "function_tolerance: must be > 0");
  if (!(std::isfinite(range_loss_sigmas) && range_loss_sigmas >= 0.0))
    return fail(p + "range_loss_sigmas: must be finite and >= 0 (0 = no robust loss on ranges)");
  return ok_status();
}

Result<LocalBaResult> local_bundle_adjust(std::vector<BaKeyframe>* keyframes, std::vector<BaPoint>* points,
                                          const std::vector<BaObservation>& obs, const RigExtrinsics& T_rig_cam,
                                          const LocalBaOptions& options) {
  if (Status s = options.validate(); !s) return s.error();
  if (keyframes->empty()) return fail("local_ba: no keyframes");
  for (std::size_t i = 0; i < obs.size(); ++i) {
    const BaObservation& o = obs[i];
    const std::string w = "observations[" + std::to_string(i) + "]";
    if (o.keyframe >= keyframes->size()) return fail(w + ".keyframe: out of range");
    if (o.point >= points->size()) return fail(w + ".point: out of range");
    if (o.camera_index >= T_rig_cam.size()) return fail(w + ".camera_index: not a camera of the rig");
    if (!o.bearing_cam.allFinite() || std::abs(o.bearing_cam.norm() - 1.0) > 1e-3)
      return fail(w + ".bearing_cam: must be a finite unit vector");
    if (o.range_m && !(std::isfinite(*o.range_m) && *o.range_m > 0.0 && std::isfinite(o.range_sigma_m) &&
                       o.range_sigma_m > 0.0))
      return fail(w + ".range_m: range and range_sigma_m must be finite and > 0");
  }

  std::vector<std::array<double, 7>> blocks(keyframes->size());
  for (std::size_t k = 0; k < keyframes->size(); ++k) pose_to_block((*keyframes)[k].T_world_rig, blocks[k].data());

  ceres::Problem::Options po;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  PoseManifold manifold;
  std::unique_ptr<ceres::LossFunction> loss;
  const double a = options.loss_scale_rad / options.bearing_sigma_rad;
  if (options.loss == LossType::huber) loss = std::make_unique<ceres::HuberLoss>(a);
  if (options.loss == LossType::cauchy) loss = std::make_unique<ceres::CauchyLoss>(a);
  // LiDAR ranges at depth edges can be metres off: Huber on them too, at
  // range_loss_sigmas (whitened units). 0 = plain least squares.
  std::unique_ptr<ceres::LossFunction> range_loss;
  if (options.range_loss_sigmas > 0) range_loss = std::make_unique<ceres::HuberLoss>(options.range_loss_sigmas);

  for (const BaObservation& o : obs) {
    double* pose = blocks[o.keyframe].data();
    double* point = (*points)[o.point].p_world.data();
    problem.AddResidualBlock(
        MultiCentreTangentPointCost::Create(o.bearing_cam, T_rig_cam[o.camera_index], options.bearing_sigma_rad),
        loss.get(), pose, point);
    if (o.range_m)
      problem.AddResidualBlock(RangePriorCost::Create(T_rig_cam[o.camera_index], *o.range_m, o.range_sigma_m),
                               range_loss.get(), pose, point);
  }
  bool any_fixed = false;
  for (std::size_t k = 0; k < keyframes->size(); ++k) {
    if (!problem.HasParameterBlock(blocks[k].data())) continue;
    problem.SetManifold(blocks[k].data(), &manifold);
    if ((*keyframes)[k].fixed) {
      problem.SetParameterBlockConstant(blocks[k].data());
      any_fixed = true;
    }
  }
  if (!any_fixed && problem.HasParameterBlock(blocks[0].data())) problem.SetParameterBlockConstant(blocks[0].data());
  for (BaPoint& p : *points)
    if (p.fixed && problem.HasParameterBlock(p.p_world.data())) problem.SetParameterBlockConstant(p.p_world.data());

  ceres::Solver::Options so;
  so.linear_solver_type = ceres::SPARSE_SCHUR;
  so.max_num_iterations = options.max_iterations;
  so.function_tolerance = options.function_tolerance;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  if (summary.termination_type == ceres::FAILURE)
    return fail("local_ba: the solver failed: " + summary.message);

  for (std::size_t k = 0; k < keyframes->size(); ++k) (*keyframes)[k].T_world_rig = block_to_pose(blocks[k].data());
  LocalBaResult r;
  r.iterations = summary.num_successful_steps + summary.num_unsuccessful_steps;
  r.initial_cost = summary.initial_cost;
  r.final_cost = summary.final_cost;
  r.converged = summary.termination_type == ceres::CONVERGENCE;
  return r;
}

}  // namespace omnislam::estimation
