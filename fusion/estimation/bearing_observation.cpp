#include "fusion/estimation/bearing_observation.hpp"

#include <cmath>
#include <string>

#include "fusion/estimation/se3.hpp"

namespace omnislam::estimation {

Status validate_observations(const std::vector<BearingObservation>& observations,
                             const RigExtrinsics& T_rig_cam) {
  for (std::size_t i = 0; i < observations.size(); ++i) {
    const BearingObservation& o = observations[i];
    const std::string where = "observations[" + std::to_string(i) + "]";
    if (o.camera_index >= T_rig_cam.size())
      return fail(where + ".camera_index: " + std::to_string(o.camera_index) +
                  " is not a camera of the rig (" + std::to_string(T_rig_cam.size()) + " cameras)");
    if (!o.bearing_cam.allFinite() || std::abs(o.bearing_cam.norm() - 1.0) > 1e-3)
      return fail(where + ".bearing_cam: must be a finite unit vector");
    if (!o.p_world.allFinite()) return fail(where + ".p_world: must be finite");
    if (!std::isfinite(o.weight) || !(o.weight > 0.0))
      return fail(where + ".weight: must be finite and > 0");
  }
  return ok_status();
}

double angular_error_rad(const BearingObservation& obs, const RigExtrinsics& T_rig_cam,
                         const Eigen::Isometry3d& T_world_rig) {
  const Eigen::Vector3d p_cam = (T_world_rig * T_rig_cam[obs.camera_index]).inverse() * obs.p_world;
  return angle_between(obs.bearing_cam, p_cam);
}

}  // namespace omnislam::estimation
