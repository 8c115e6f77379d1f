// Reporting an Evaluation: a table for the terminal, JSON for scripts
// (schema in docs/evaluation.md).
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "common/core/result.hpp"
#include "common/eval/evaluate.hpp"

namespace omnislam::eval {

/// Human-readable title, e.g. "APE w.r.t. translation (m), SE(3) Umeyama alignment".
std::string title(const Evaluation& evaluation);

/// Multi-line table: inputs, matches, alignment (with scale), statistics.
std::string format_table(const Evaluation& evaluation);

/// Everything in the table plus the per-error arrays.
nlohmann::json to_json(const Evaluation& evaluation);

/// Writes to_json() to `path` (indented); error names the file.
Status write_json(const Evaluation& evaluation, const std::string& path);

}  // namespace omnislam::eval
