#include "fusion/estimation/odometry_config.hpp"

#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <type_traits>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

namespace omnislam::estimation {
namespace {

// One setter per key: reads the YAML scalar into the field or says why not.
using Setter = std::function<Status(OdometryOptions&, const YAML::Node&)>;
using Section = std::map<std::string, Setter>;

template <class T, class Ref>
Setter scalar(Ref ref) {
  return [ref](OdometryOptions& o, const YAML::Node& n) -> Status {
    using Field = std::remove_reference_t<decltype(ref(o))>;
    try {
      ref(o) = static_cast<Field>(n.as<T>());
    } catch (const YAML::Exception&) {
      return fail("expected a value of the field's type");
    }
    return ok_status();
  };
}

template <class Ref, class Parse>
Setter enumerated(Ref ref, Parse parse) {
  return [ref, parse](OdometryOptions& o, const YAML::Node& n) -> Status {
    std::string s;
    try {
      s = n.as<std::string>();
    } catch (const YAML::Exception&) {
      return fail("expected a name");
    }
    auto v = parse(s);
    if (!v) return v.error();
    ref(o) = *v;
    return ok_status();
  };
}

#define OMNI_FIELD(T, path) scalar<T>([](OdometryOptions& o) -> auto& { return o.path; })

// Section "" holds the top-level OdometryOptions keys.
const std::map<std::string, Section>& sections() {
  static const std::map<std::string, Section> s = {
      {"",
       {
           {"min_init_points", OMNI_FIELD(int, min_init_points)},
           {"min_tracking_inliers", OMNI_FIELD(int, min_tracking_inliers)},
           {"ransac_below_support", OMNI_FIELD(double, ransac_below_support)},
           {"lidar_points_every_frame", OMNI_FIELD(bool, lidar_points_every_frame)},
           {"fuse_lidar_ranges", OMNI_FIELD(bool, fuse_lidar_ranges)},
           {"max_fused_ranges", OMNI_FIELD(int, max_fused_ranges)},
           {"max_range_m", OMNI_FIELD(double, max_range_m)},
           {"max_track_views", OMNI_FIELD(int, max_track_views)},
           {"refine_gate_rad", OMNI_FIELD(double, refine_gate_rad)},
           {"keyframe_max_interval_s", OMNI_FIELD(double, keyframe_max_interval_s)},
           {"keyframe_min_parallax_rad", OMNI_FIELD(double, keyframe_min_parallax_rad)},
           {"keyframe_inlier_ratio", OMNI_FIELD(double, keyframe_inlier_ratio)},
           {"local_ba_keyframes", OMNI_FIELD(int, local_ba_keyframes)},
           {"local_ba_async", OMNI_FIELD(bool, local_ba_async)},
           {"two_view_init", OMNI_FIELD(bool, two_view_init)},
           {"init_min_parallax_rad", OMNI_FIELD(double, init_min_parallax_rad)},
           {"init_max_frames", OMNI_FIELD(int, init_max_frames)},
           {"init_ransac_threshold_rad", OMNI_FIELD(double, init_ransac_threshold_rad)},
           {"refind", OMNI_FIELD(bool, refind)},
           {"refind_window_rad", OMNI_FIELD(double, refind_window_rad)},
           {"refind_max_hamming", OMNI_FIELD(int, refind_max_hamming)},
           {"refind_ratio", OMNI_FIELD(double, refind_ratio)},
           {"reinit_lost_frames", OMNI_FIELD(int, reinit_lost_frames)},
           {"max_extrapolation_s", OMNI_FIELD(double, max_extrapolation_s)},
           {"reinit_accel_sigma_mps2", OMNI_FIELD(double, reinit_accel_sigma_mps2)},
           {"reinit_angular_accel_sigma_radps2", OMNI_FIELD(double, reinit_angular_accel_sigma_radps2)},
           {"cull_min_checks", OMNI_FIELD(int, cull_min_checks)},
           {"cull_max_outlier_ratio", OMNI_FIELD(double, cull_max_outlier_ratio)},
           {"cull_unseen_frames", OMNI_FIELD(int, cull_unseen_frames)},
           {"guard", OMNI_FIELD(bool, guard)},
           {"guard_min_inlier_ratio", OMNI_FIELD(double, guard_min_inlier_ratio)},
           {"guard_min_inlier_drop", OMNI_FIELD(double, guard_min_inlier_drop)},
           {"guard_max_accel_mps2", OMNI_FIELD(double, guard_max_accel_mps2)},
           {"guard_max_angular_accel_radps2", OMNI_FIELD(double, guard_max_angular_accel_radps2)},
           {"guard_min_jump_m", OMNI_FIELD(double, guard_min_jump_m)},
           {"guard_min_jump_rad", OMNI_FIELD(double, guard_min_jump_rad)},
           {"guard_jump_min_inlier_ratio", OMNI_FIELD(double, guard_jump_min_inlier_ratio)},
           {"guard_covariance_inflation", OMNI_FIELD(double, guard_covariance_inflation)},
       }},
      {"pose_optimizer",
       {
           {"centre_model", enumerated([](OdometryOptions& o) -> auto& { return o.pose.centre_model; },
                                       parse_centre_model)},
           {"tangent_residual", OMNI_FIELD(bool, pose.tangent_residual)},
           {"analytic_jacobian", OMNI_FIELD(bool, pose.analytic_jacobian)},
           {"bearing_sigma_rad", OMNI_FIELD(double, pose.bearing_sigma_rad)},
           {"loss", enumerated([](OdometryOptions& o) -> auto& { return o.pose.loss; }, parse_loss_type)},
           {"loss_scale_rad", OMNI_FIELD(double, pose.loss_scale_rad)},
           {"inlier_threshold_rad", OMNI_FIELD(double, pose.inlier_threshold_rad)},
           {"refine_on_inliers", OMNI_FIELD(bool, pose.refine_on_inliers)},
           {"max_iterations", OMNI_FIELD(int, pose.max_iterations)},
           {"function_tolerance", OMNI_FIELD(double, pose.function_tolerance)},
           {"parameter_tolerance", OMNI_FIELD(double, pose.parameter_tolerance)},
           {"min_inliers", OMNI_FIELD(int, pose.min_inliers)},
       }},
      {"ransac_pose",
       {
           {"inlier_threshold_rad", OMNI_FIELD(double, ransac.inlier_threshold_rad)},
           {"confidence", OMNI_FIELD(double, ransac.confidence)},
           {"max_iterations", OMNI_FIELD(int, ransac.max_iterations)},
           {"min_iterations", OMNI_FIELD(int, ransac.min_iterations)},
           {"min_inliers", OMNI_FIELD(int, ransac.min_inliers)},
           {"min_sample_angle_rad", OMNI_FIELD(double, ransac.min_sample_angle_rad)},
           {"seed", OMNI_FIELD(std::uint64_t, ransac.seed)},
       }},
      {"triangulation",
       {
           {"bearing_sigma_rad", OMNI_FIELD(double, triangulation.bearing_sigma_rad)},
           {"min_parallax_rad", OMNI_FIELD(double, triangulation.min_parallax_rad)},
           {"max_error_rad", OMNI_FIELD(double, triangulation.max_error_rad)},
           {"max_distance_m", OMNI_FIELD(double, triangulation.max_distance_m)},
           {"max_iterations", OMNI_FIELD(int, triangulation.max_iterations)},
       }},
      {"local_ba",
       {
           {"bearing_sigma_rad", OMNI_FIELD(double, local_ba.bearing_sigma_rad)},
           {"loss", enumerated([](OdometryOptions& o) -> auto& { return o.local_ba.loss; }, parse_loss_type)},
           {"loss_scale_rad", OMNI_FIELD(double, local_ba.loss_scale_rad)},
           {"max_iterations", OMNI_FIELD(int, local_ba.max_iterations)},
           {"function_tolerance", OMNI_FIELD(double, local_ba.function_tolerance)},
           {"range_loss_sigmas", OMNI_FIELD(double, local_ba.range_loss_sigmas)},
       }},
      {"extrinsics_refinement",
       {
           {"enabled", OMNI_FIELD(bool, extrinsics_refinement.enabled)},
           {"prior_sigma_rad", OMNI_FIELD(double, extrinsics_refinement.prior_sigma_rad)},
           {"gauge_sigma_rad", OMNI_FIELD(double, extrinsics_refinement.gauge_sigma_rad)},
           {"max_sigma_rad", OMNI_FIELD(double, extrinsics_refinement.max_sigma_rad)},
           {"min_frames", OMNI_FIELD(int, extrinsics_refinement.min_frames)},
           {"huber_sigmas", OMNI_FIELD(double, extrinsics_refinement.huber_sigmas)},
           {"max_correction_rad", OMNI_FIELD(double, extrinsics_refinement.max_correction_rad)},
       }},
  };
  return s;
}

#undef OMNI_FIELD

Status read_section(OdometryOptions& o, const YAML::Node& node, const std::string& name, const Section& setters,
                    const std::string& where) {
  if (!node.IsMap()) return fail(fmt::format("{}: expected a map of settings", where));
  for (const auto& kv : node) {
    std::string key;
    try {
      key = kv.first.as<std::string>();
    } catch (const YAML::Exception&) {
      return fail(fmt::format("{}: a key is not a string", where));
    }
    const std::string full = where + "." + key;
    if (name.empty() && sections().count(key) && !key.empty()) {
      if (Status s = read_section(o, kv.second, key, sections().at(key), full); !s) return s;
      continue;
    }
    const auto it = setters.find(key);
    if (it == setters.end()) return fail(fmt::format("{}: unknown key", full));
    if (!kv.second.IsScalar()) return fail(fmt::format("{}: expected a single value", full));
    if (Status s = it->second(o, kv.second); !s)
      return fail(fmt::format("{}: {} (got '{}')", full, s.message(), kv.second.as<std::string>()));
  }
  return ok_status();
}

}  // namespace

Result<OdometryOptions> odometry_options_from_yaml(const YAML::Node& root) {
  OdometryOptions options;
  const YAML::Node section = root.IsMap() ? root["optimiser"] : YAML::Node();
  if (section && !section.IsNull()) {
    if (Status s = read_section(options, section, "", sections().at(""), "optimiser"); !s) return s.error();
  }
  if (Status s = options.validate(); !s) return s.error();
  return options;
}

Result<OdometryOptions> odometry_options_from_yaml_text(const std::string& text, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    return fail(fmt::format("{}: not valid YAML: {}", source, e.what()));
  }
  auto r = odometry_options_from_yaml(root);
  if (!r) return r.error().context(source);
  return r;
}

Result<OdometryOptions> odometry_options_from_yaml_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) return fail(fmt::format("{}: cannot open the optimiser config file", path));
  std::stringstream ss;
  ss << in.rdbuf();
  return odometry_options_from_yaml_text(ss.str(), path);
}

std::vector<std::string> odometry_options_keys() {
  std::vector<std::string> keys;
  for (const auto& [section, setters] : sections())
    for (const auto& [key, setter] : setters) keys.push_back(section.empty() ? key : section + "." + key);
  return keys;
}

}  // namespace omnislam::estimation
