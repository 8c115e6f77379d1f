#include "fusion/depth/depth_config.hpp"

#include <cmath>
#include <functional>
#include <map>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "common/core/yaml_section.hpp"
namespace omnislam::depth {
namespace {

Error bad(const char* key, const std::string& why) {
  return fail(fmt::format("depth.{}: {}", key, why));
}

bool finite_positive(double v) { return std::isfinite(v) && v > 0; }
bool finite_non_negative(double v) { return std::isfinite(v) && v >= 0; }

}  // namespace

Status DepthConfig::validate() const {
  if (!finite_positive(angular_radius_rad) || angular_radius_rad > 0.5)
    return bad("angular_radius_rad", fmt::format("must be in (0, 0.5], got {}", angular_radius_rad));
  if (!finite_non_negative(radius_per_beam_spacing) || radius_per_beam_spacing > 10)
    return bad("radius_per_beam_spacing",
               fmt::format("must be in [0, 10], got {}", radius_per_beam_spacing));
  if (!finite_positive(min_angular_radius_rad))
    return bad("min_angular_radius_rad", fmt::format("must be > 0, got {}", min_angular_radius_rad));
  if (!finite_positive(max_angular_radius_rad) || max_angular_radius_rad > 0.5 ||
      max_angular_radius_rad < min_angular_radius_rad)
    return bad("max_angular_radius_rad",
               fmt::format("must be in [min_angular_radius_rad, 0.5], got {}", max_angular_radius_rad));
  if (!std::isfinite(widen_factor) || widen_factor < 1 || widen_factor > 10)
    return bad("widen_factor", fmt::format("must be in [1, 10], got {}", widen_factor));
  if (!finite_non_negative(split_gap_abs_m))
    return bad("split_gap_abs_m", fmt::format("must be >= 0, got {}", split_gap_abs_m));
  if (!finite_non_negative(split_gap_rel))
    return bad("split_gap_rel", fmt::format("must be >= 0, got {}", split_gap_rel));
  if (split_gap_abs_m == 0 && split_gap_rel == 0)
    return bad("split_gap_abs_m", "split_gap_abs_m and split_gap_rel are both 0 (every gap would split)");
  if (!std::isfinite(edge_cone_fraction) || edge_cone_fraction < 0 || edge_cone_fraction > 1)
    return bad("edge_cone_fraction", fmt::format("must be in [0, 1], got {}", edge_cone_fraction));
  if (!std::isfinite(edge_sigma_factor) || edge_sigma_factor < 0 || edge_sigma_factor > 10)
    return bad("edge_sigma_factor", fmt::format("must be in [0, 10], got {}", edge_sigma_factor));
  if (min_support < 3 || min_support > 65535)
    return bad("min_support", fmt::format("must be in [3, 65535] (a plane needs 3 points), got {}", min_support));
  if (!finite_positive(max_plane_rms_m))
    return bad("max_plane_rms_m", fmt::format("must be > 0, got {}", max_plane_rms_m));
  if (!finite_non_negative(max_plane_rms_rel))
    return bad("max_plane_rms_rel", fmt::format("must be >= 0, got {}", max_plane_rms_rel));
  if (!finite_positive(max_incidence_rad) || max_incidence_rad >= M_PI / 2)
    return bad("max_incidence_rad", fmt::format("must be in (0, pi/2), got {}", max_incidence_rad));
  if (!finite_positive(max_spread_m))
    return bad("max_spread_m", fmt::format("must be > 0, got {}", max_spread_m));
  if (!finite_non_negative(max_spread_rel))
    return bad("max_spread_rel", fmt::format("must be >= 0, got {}", max_spread_rel));
  if (!finite_non_negative(min_range_m))
    return bad("min_range_m", fmt::format("must be >= 0, got {}", min_range_m));
  if (!finite_positive(max_range_m) || max_range_m <= min_range_m)
    return bad("max_range_m", fmt::format("must be > min_range_m ({}), got {}", min_range_m, max_range_m));
  if (max_scan_age_ns <= 0)
    return bad("max_scan_age_ns", fmt::format("must be > 0, got {}", max_scan_age_ns));
  if (!finite_non_negative(range_noise_floor_m))
    return bad("range_noise_floor_m", fmt::format("must be >= 0, got {}", range_noise_floor_m));
  if (!finite_non_negative(bearing_sigma_rad))
    return bad("bearing_sigma_rad", fmt::format("must be >= 0, got {}", bearing_sigma_rad));
  if (lidar_clock_offset_ns < -10'000'000'000LL || lidar_clock_offset_ns > 10'000'000'000LL)
    return bad("lidar_clock_offset_ns", fmt::format("must be within +-10 s (1e10 ns), got {}", lidar_clock_offset_ns));
  if (deskew_bin_ns < 0)
    return bad("deskew_bin_ns", fmt::format("must be >= 0, got {}", deskew_bin_ns));
  if (max_extrapolation_ns < 0)
    return bad("max_extrapolation_ns", fmt::format("must be >= 0, got {}", max_extrapolation_ns));
  if (scan_buffer < 1 || scan_buffer > 64)
    return bad("scan_buffer", fmt::format("must be in [1, 64], got {}", scan_buffer));
  return {};
}

static Result<DepthConfig> parse_depth_config_unguarded(const std::string& text, const std::string& source) {
  DepthConfig c;
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    return fail(source + ": " + e.what());
  }
  if (!root.IsMap() && !root.IsNull()) return fail(source + ": expected a YAML map (with a 'depth:' section)");
  const YAML::Node d = root["depth"];
  if (!d) return c;
  if (!d.IsMap()) return fail(source + ": 'depth' must be a map");
  using Setter = std::function<void(const YAML::Node&)>;
  const std::map<std::string, Setter> setters = {
      {"angular_radius_rad", [&](const YAML::Node& n) { c.angular_radius_rad = n.as<double>(); }},
      {"radius_per_beam_spacing", [&](const YAML::Node& n) { c.radius_per_beam_spacing = n.as<double>(); }},
      {"min_angular_radius_rad", [&](const YAML::Node& n) { c.min_angular_radius_rad = n.as<double>(); }},
      {"max_angular_radius_rad", [&](const YAML::Node& n) { c.max_angular_radius_rad = n.as<double>(); }},
      {"index",
       [&](const YAML::Node& n) {
         const auto s = n.as<std::string>();
         if (s == "grid") c.index = IndexKind::kGrid;
         else if (s == "kdtree") c.index = IndexKind::kKdTree;
         else throw YAML::Exception(n.Mark(), "expected grid or kdtree, got '" + s + "'");
       }},
      {"widen_factor", [&](const YAML::Node& n) { c.widen_factor = n.as<double>(); }},
      {"split_gap_abs_m", [&](const YAML::Node& n) { c.split_gap_abs_m = n.as<double>(); }},
      {"split_gap_rel", [&](const YAML::Node& n) { c.split_gap_rel = n.as<double>(); }},
      {"edge_cone_fraction", [&](const YAML::Node& n) { c.edge_cone_fraction = n.as<double>(); }},
      {"edge_sigma_factor", [&](const YAML::Node& n) { c.edge_sigma_factor = n.as<double>(); }},
      {"edge_parallax", [&](const YAML::Node& n) { c.edge_parallax = n.as<bool>(); }},
      {"min_support", [&](const YAML::Node& n) { c.min_support = n.as<int>(); }},
      {"max_plane_rms_m", [&](const YAML::Node& n) { c.max_plane_rms_m = n.as<double>(); }},
      {"max_plane_rms_rel", [&](const YAML::Node& n) { c.max_plane_rms_rel = n.as<double>(); }},
      {"max_incidence_rad", [&](const YAML::Node& n) { c.max_incidence_rad = n.as<double>(); }},
      {"max_spread_m", [&](const YAML::Node& n) { c.max_spread_m = n.as<double>(); }},
      {"max_spread_rel", [&](const YAML::Node& n) { c.max_spread_rel = n.as<double>(); }},
      {"min_range_m", [&](const YAML::Node& n) { c.min_range_m = n.as<double>(); }},
      {"max_range_m", [&](const YAML::Node& n) { c.max_range_m = n.as<double>(); }},
      {"max_scan_age_ns", [&](const YAML::Node& n) { c.max_scan_age_ns = n.as<std::int64_t>(); }},
      {"lidar_clock_offset_ns", [&](const YAML::Node& n) { c.lidar_clock_offset_ns = n.as<std::int64_t>(); }},
      {"range_noise_floor_m", [&](const YAML::Node& n) { c.range_noise_floor_m = n.as<double>(); }},
      {"bearing_sigma_rad", [&](const YAML::Node& n) { c.bearing_sigma_rad = n.as<double>(); }},
      {"deskew_bin_ns", [&](const YAML::Node& n) { c.deskew_bin_ns = n.as<std::int64_t>(); }},
      {"max_extrapolation_ns", [&](const YAML::Node& n) { c.max_extrapolation_ns = n.as<std::int64_t>(); }},
      {"scan_buffer", [&](const YAML::Node& n) { c.scan_buffer = n.as<int>(); }},
  };
  for (const auto& kv : d) {
    const std::string key = kv.first.as<std::string>();
    const std::string where = source + ": depth." + key;
    auto it = setters.find(key);
    if (it == setters.end()) return fail(where + ": unknown key");
    try {
      it->second(kv.second);
    } catch (const YAML::Exception& e) {
      return fail(where + ": " + e.what());
    }
  }
  if (auto s = c.validate(); !s) return s.error().context(source);
  return c;
}

Result<DepthConfig> parse_depth_config(const std::string& text, const std::string& source) {
  return yaml_section::guarded(source, [&] { return parse_depth_config_unguarded(text, source); });
}

Result<DepthConfig> read_depth_config(const std::string& path) {
  YAML::Node probe;
  std::string text;
  try {
    probe = YAML::LoadFile(path);
    text = YAML::Dump(probe);
  } catch (const YAML::Exception& e) {
    return fail(path + ": " + e.what());
  }
  return parse_depth_config(text, path);
}

}  // namespace omnislam::depth
