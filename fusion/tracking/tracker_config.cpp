#include "fusion/tracking/tracker_config.hpp"

#include <cmath>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "common/core/yaml_section.hpp"

namespace omnislam::tracking {
namespace {

Error bad(const std::string& key, const std::string& what) {
  return fail(fmt::format("tracker.{}: {}", key, what));
}

// One setter per key: reads the YAML scalar into the field or says why not.
using Setters = yaml_section::Setters<TrackerConfig>;
template <class T, class Field>
yaml_section::Setter<TrackerConfig> field(Field TrackerConfig::*member) {
  return yaml_section::field<T>(member);
}

const Setters& setters() {
  static const Setters s = {
      {"cell_size_px", field<int>(&TrackerConfig::cell_size_px)},
      {"max_per_cell", field<int>(&TrackerConfig::max_per_cell)},
      {"max_live_features", field<int>(&TrackerConfig::max_live_features)},
      {"fast_threshold", field<int>(&TrackerConfig::fast_threshold)},
      {"fast_nonmax", field<bool>(&TrackerConfig::fast_nonmax)},
      {"rescan_frames", field<int>(&TrackerConfig::rescan_frames)},
      {"min_distance_px", field<double>(&TrackerConfig::min_distance_px)},
      {"border_margin_px", field<int>(&TrackerConfig::border_margin_px)},
      {"circle_margin_px", field<double>(&TrackerConfig::circle_margin_px)},
      {"mask_file", field<std::string>(&TrackerConfig::mask_file)},
      {"pyramid_levels", field<int>(&TrackerConfig::pyramid_levels)},
      {"klt_window_px", field<int>(&TrackerConfig::klt_window_px)},
      {"klt_iterations", field<int>(&TrackerConfig::klt_iterations)},
      {"klt_epsilon_px", field<double>(&TrackerConfig::klt_epsilon_px)},
      {"fb_threshold_px", field<double>(&TrackerConfig::fb_threshold_px)},
      {"fb_levels", field<int>(&TrackerConfig::fb_levels)},
      {"flow_prior", field<bool>(&TrackerConfig::flow_prior)},
      {"flow_prior_levels", field<int>(&TrackerConfig::flow_prior_levels)},
      {"flow_prior_backward_from_scratch", field<bool>(&TrackerConfig::flow_prior_backward_from_scratch)},
      {"anchor_refinement", field<bool>(&TrackerConfig::anchor_refinement)},
      {"anchor_window_px", field<int>(&TrackerConfig::anchor_window_px)},
      {"anchor_iterations", field<int>(&TrackerConfig::anchor_iterations)},
      {"anchor_epsilon_px", field<double>(&TrackerConfig::anchor_epsilon_px)},
      {"anchor_min_zncc", field<double>(&TrackerConfig::anchor_min_zncc)},
      {"anchor_max_shift_px", field<double>(&TrackerConfig::anchor_max_shift_px)},
      {"anchor_max_scale", field<double>(&TrackerConfig::anchor_max_scale)},
      {"anchor_patience_frames", field<int>(&TrackerConfig::anchor_patience_frames)},
      {"gain_compensation", field<bool>(&TrackerConfig::gain_compensation)},
      {"gain_compensation_min_change", field<double>(&TrackerConfig::gain_compensation_min_change)},
      {"ransac_threshold_rad", field<double>(&TrackerConfig::ransac_threshold_rad)},
      {"ransac_max_iterations", field<int>(&TrackerConfig::ransac_max_iterations)},
      {"ransac_confidence", field<double>(&TrackerConfig::ransac_confidence)},
      {"ransac_min_points", field<int>(&TrackerConfig::ransac_min_points)},
      {"ransac_seed", field<std::uint32_t>(&TrackerConfig::ransac_seed)},
      {"orb_enabled", field<bool>(&TrackerConfig::orb_enabled)},
      {"orb_patch_size", field<int>(&TrackerConfig::orb_patch_size)},
      {"orb_refresh_frames", field<int>(&TrackerConfig::orb_refresh_frames)},
      {"default_quota", field<int>(&TrackerConfig::default_quota)},
  };
  return s;
}

}  // namespace

Status TrackerConfig::validate() const {
  if (cell_size_px < 8) return bad("cell_size_px", fmt::format("must be >= 8 px, got {}", cell_size_px));
  if (max_per_cell < 1) return bad("max_per_cell", fmt::format("must be >= 1, got {}", max_per_cell));
  if (max_live_features < 0)
    return bad("max_live_features", fmt::format("must be >= 0 (0 = no cap), got {}", max_live_features));
  if (fast_threshold < 1 || fast_threshold > 254)
    return bad("fast_threshold", fmt::format("must be in [1, 254], got {}", fast_threshold));
  if (rescan_frames < 1) return bad("rescan_frames", fmt::format("must be >= 1, got {}", rescan_frames));
  if (!(min_distance_px >= 0.0 && std::isfinite(min_distance_px)))
    return bad("min_distance_px", fmt::format("must be >= 0 px, got {}", min_distance_px));
  const int min_border = std::max(3, orb_enabled ? orb_patch_size : 0);
  if (border_margin_px < min_border)
    return bad("border_margin_px",
               fmt::format("must be >= {} px (FAST circle 3 px, ORB patch orb_patch_size), got {}",
                           min_border, border_margin_px));
  if (!(circle_margin_px >= 0.0 && std::isfinite(circle_margin_px)))
    return bad("circle_margin_px", fmt::format("must be >= 0 px, got {}", circle_margin_px));
  if (pyramid_levels < 0 || pyramid_levels > 8)
    return bad("pyramid_levels", fmt::format("must be in [0, 8], got {}", pyramid_levels));
  if (klt_window_px < 5 || klt_window_px > 101 || klt_window_px % 2 == 0)
    return bad("klt_window_px", fmt::format("must be odd and in [5, 101] px, got {}", klt_window_px));
  if (klt_iterations < 1 || klt_iterations > 1000)
    return bad("klt_iterations", fmt::format("must be in [1, 1000], got {}", klt_iterations));
  if (!(klt_epsilon_px > 0.0 && std::isfinite(klt_epsilon_px)))
    return bad("klt_epsilon_px", fmt::format("must be > 0 px, got {}", klt_epsilon_px));
  if (!std::isfinite(fb_threshold_px))
    return bad("fb_threshold_px", "must be finite (<= 0 disables the check)");
  if (fb_levels < -1 || fb_levels > pyramid_levels)
    return bad("fb_levels", fmt::format("must be -1 (a full track back) or in [0, pyramid_levels = {}], got {}",
                                        pyramid_levels, fb_levels));
  if (flow_prior_levels < 0 || flow_prior_levels > pyramid_levels)
    return bad("flow_prior_levels", fmt::format("must be in [0, pyramid_levels = {}], got {}", pyramid_levels,
                                                flow_prior_levels));
  if (anchor_window_px < 5 || anchor_window_px > 41 || anchor_window_px % 2 == 0)
    return bad("anchor_window_px", fmt::format("must be odd and in [5, 41] px, got {}", anchor_window_px));
  if (anchor_window_px / 2 + 2 > border_margin_px)
    return bad("anchor_window_px", fmt::format("half of it + 2 px must be within border_margin_px = {}, got {}",
                                               border_margin_px, anchor_window_px));
  if (anchor_iterations < 1 || anchor_iterations > 100)
    return bad("anchor_iterations", fmt::format("must be in [1, 100], got {}", anchor_iterations));
  if (!(anchor_epsilon_px > 0 && anchor_epsilon_px <= 1))
    return bad("anchor_epsilon_px", fmt::format("must be in (0, 1] px, got {}", anchor_epsilon_px));
  if (!(anchor_min_zncc >= -1.0 && anchor_min_zncc <= 1.0))
    return bad("anchor_min_zncc", fmt::format("must be in [-1, 1], got {}", anchor_min_zncc));
  if (!(anchor_max_shift_px > 0.0 && std::isfinite(anchor_max_shift_px)))
    return bad("anchor_max_shift_px", fmt::format("must be > 0 px, got {}", anchor_max_shift_px));
  if (!(anchor_max_scale > 1.0 && std::isfinite(anchor_max_scale)))
    return bad("anchor_max_scale", fmt::format("must be > 1, got {}", anchor_max_scale));
  if (anchor_patience_frames < 0 || anchor_patience_frames > 1000)
    return bad("anchor_patience_frames", fmt::format("must be in [0, 1000], got {}", anchor_patience_frames));
  if (!(gain_compensation_min_change >= 0.0 && gain_compensation_min_change <= 1.0))
    return bad("gain_compensation_min_change",
               fmt::format("must be in [0, 1] (relative gain change), got {}", gain_compensation_min_change));
  if (!(ransac_threshold_rad > 0.0 && ransac_threshold_rad < 0.5))
    return bad("ransac_threshold_rad",
               fmt::format("must be in (0, 0.5) rad, got {}", ransac_threshold_rad));
  if (ransac_max_iterations < 1 || ransac_max_iterations > 100000)
    return bad("ransac_max_iterations",
               fmt::format("must be in [1, 100000], got {}", ransac_max_iterations));
  if (!(ransac_confidence > 0.0 && ransac_confidence < 1.0))
    return bad("ransac_confidence", fmt::format("must be in (0, 1), got {}", ransac_confidence));
  if (ransac_min_points < 8)
    return bad("ransac_min_points",
               fmt::format("must be >= 8 (the 8-point sample), got {}", ransac_min_points));
  if (orb_patch_size < 7 || orb_patch_size > 63)
    return bad("orb_patch_size", fmt::format("must be in [7, 63] px, got {}", orb_patch_size));
  if (orb_refresh_frames < 0)
    return bad("orb_refresh_frames", fmt::format("must be >= 0 (0 = never), got {}", orb_refresh_frames));
  if (default_quota < 0) return bad("default_quota", fmt::format("must be >= 0, got {}", default_quota));
  return ok_status();
}

std::vector<std::string> TrackerConfig::keys() { return yaml_section::keys(setters()); }

Result<TrackerConfig> TrackerConfig::from_yaml(const std::string& text, const std::string& source) {
  return yaml_section::from_text<TrackerConfig>(text, source, "tracker", setters());
}

Result<TrackerConfig> TrackerConfig::from_yaml_file(const std::string& path) {
  return yaml_section::from_file<TrackerConfig>(path, "tracker", setters());
}

}  // namespace omnislam::tracking
