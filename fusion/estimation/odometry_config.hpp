// OdometryOptions from YAML: the `optimiser:` section of a service or test
// config file. Top-level keys are the OdometryOptions field names; the
// nested options sit in sub-sections `pose_optimizer:`, `ransac_pose:`,
// `triangulation:`, `local_ba:` with their field names as keys. Missing keys
// keep their defaults; unknown keys, wrong types and invalid values are
// errors naming the file and the key ("cfg.yaml: optimiser.local_ba.loss:
// ..."). Every key is documented in docs/estimation.md (checked by a test).
#pragma once

#include <string>
#include <vector>

#include "common/core/result.hpp"
#include "fusion/estimation/panoramic_odometry.hpp"

namespace YAML {
class Node;
}

namespace omnislam::estimation {

/// Reads the `optimiser:` section of a YAML file (a missing section =
/// defaults) and validates the result.
Result<OdometryOptions> odometry_options_from_yaml_file(const std::string& path);

/// Same from a parsed document (its root map holding `optimiser:`).
Result<OdometryOptions> odometry_options_from_yaml(const YAML::Node& root);

/// Same from YAML text; `source` names it in errors.
Result<OdometryOptions> odometry_options_from_yaml_text(const std::string& text,
                                                        const std::string& source = "<yaml>");

/// Every key as "key" or "section.key" (e.g. "local_ba.loss"), sorted.
std::vector<std::string> odometry_options_keys();

}  // namespace omnislam::estimation
