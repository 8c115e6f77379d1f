#include "fusion/estimation/ransac_pose.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <string>

#include "fusion/estimation/p3p.hpp"
#include "fusion/estimation/se3.hpp"

namespace omnislam::estimation {

Status RansacPoseOptions::validate() const {
  const std::string p = "ransac_pose.";
  if (!(std::isfinite(inlier_threshold_rad) && inlier_threshold_rad > 0.0 && inlier_threshold_rad < M_PI))
    return fail(p + "inlier_threshold_rad: must be in (0, pi)");
  if (!(confidence > 0.0 && confidence < 1.0)) return fail(p + "confidence: must be in (0, 1)");
  if (max_iterations < 1) return fail(p + "max_iterations: must be >= 1");
  if (min_iterations < 0 || min_iterations > max_iterations)
    return fail(p + "min_iterations: must be in [0, max_iterations]");
  if (min_inliers < 3) return fail(p + "min_inliers: must be >= 3");
  if (!(std::isfinite(min_sample_angle_rad) && min_sample_angle_rad >= 0.0))
    return fail(p + "min_sample_angle_rad: must be finite and >= 0");
  return ok_status();
}

Result<RansacPoseResult> ransac_rig_pose(const std::vector<BearingObservation>& obs,
                                         const RigExtrinsics& T_rig_cam,
                                         const RansacPoseOptions& options,
                                         const std::optional<Eigen::Isometry3d>& prior) {
  if (Status s = options.validate(); !s) return s.error();
  if (Status s = validate_observations(obs, T_rig_cam); !s) return s.error();
  const std::size_t n = obs.size();

  // Observations per camera; the cameras that can be sampled.
  std::vector<std::vector<std::size_t>> by_cam(T_rig_cam.size());
  for (std::size_t i = 0; i < n; ++i) by_cam[obs[i].camera_index].push_back(i);
  std::vector<std::size_t> sample_cams;
  std::vector<double> cam_weight;
  for (std::size_t c = 0; c < by_cam.size(); ++c)
    if (by_cam[c].size() >= 3) {
      sample_cams.push_back(c);
      cam_weight.push_back(static_cast<double>(by_cam[c].size()));
    }

  // Observations in each camera frame are compared with cos(threshold).
  const double cos_thr = std::cos(options.inlier_threshold_rad);
  std::vector<std::uint8_t> scratch(n);
  auto score = [&](const Eigen::Isometry3d& T_world_rig, std::vector<std::uint8_t>* mask) {
    std::vector<Eigen::Isometry3d> T_cam_world(T_rig_cam.size());
    const Eigen::Isometry3d T_rig_world = T_world_rig.inverse();
    for (std::size_t c = 0; c < T_rig_cam.size(); ++c) T_cam_world[c] = T_rig_cam[c].inverse() * T_rig_world;
    std::size_t count = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d p = T_cam_world[obs[i].camera_index] * obs[i].p_world;
      const double pn = p.norm();
      const bool in = pn > 0.0 && obs[i].bearing_cam.dot(p) >= cos_thr * pn;
      (*mask)[i] = in;
      count += in;
    }
    return count;
  };

  RansacPoseResult best;
  best.inlier.assign(n, 0);
  if (prior) {
    best.num_inliers = score(*prior, &best.inlier);
    best.T_world_rig = *prior;
    best.prior_won = true;
    ++best.hypotheses;
  }

  std::mt19937_64 rng(options.seed);
  if (!sample_cams.empty()) {
    std::discrete_distribution<std::size_t> pick_cam(cam_weight.begin(), cam_weight.end());
    const double cos_min = std::cos(options.min_sample_angle_rad);
    long needed = options.max_iterations;
    auto update_needed = [&]() {
      const double w = static_cast<double>(best.num_inliers) / static_cast<double>(n);
      const double w3 = w * w * w;
      if (w3 <= 0.0) return;
      if (w3 >= 1.0) { needed = 0; return; }
      needed = static_cast<long>(std::ceil(std::log(1.0 - options.confidence) / std::log(1.0 - w3)));
    };
    update_needed();
    for (int it = 0; it < options.max_iterations; ++it) {
      if (it >= options.min_iterations && it >= needed) break;
      ++best.iterations;
      const std::size_t cam = sample_cams[pick_cam(rng)];
      const std::vector<std::size_t>& ids = by_cam[cam];
      std::uniform_int_distribution<std::size_t> pick(0, ids.size() - 1);
      std::array<std::size_t, 3> s{pick(rng), pick(rng), pick(rng)};
      if (s[0] == s[1] || s[0] == s[2] || s[1] == s[2]) continue;
      std::array<Eigen::Vector3d, 3> f, X;
      for (int k = 0; k < 3; ++k) {
        f[k] = obs[ids[s[k]]].bearing_cam;
        X[k] = obs[ids[s[k]]].p_world;
      }
      if (f[0].dot(f[1]) > cos_min || f[0].dot(f[2]) > cos_min || f[1].dot(f[2]) > cos_min) continue;
      for (const Eigen::Isometry3d& T_cam_world : solve_p3p(f, X)) {
        const Eigen::Isometry3d T_world_rig = (T_rig_cam[cam] * T_cam_world).inverse();
        ++best.hypotheses;
        const std::size_t count = score(T_world_rig, &scratch);
        if (count > best.num_inliers) {
          best.num_inliers = count;
          best.inlier = scratch;
          best.T_world_rig = T_world_rig;
          best.prior_won = false;
          update_needed();
        }
      }
    }
  }
  if (best.num_inliers < static_cast<std::size_t>(options.min_inliers))
    return fail("ransac_pose: best hypothesis has " + std::to_string(best.num_inliers) + " inliers of " +
                std::to_string(n) + " observations (min_inliers " + std::to_string(options.min_inliers) +
                ")");
  return best;
}

}  // namespace omnislam::estimation
