// Runs the npm MCAP validator (tests/mcap/validator/validate.js) on a file
// with the expected values as JSON; used by every test that writes MCAP.
#pragma once

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "common/core/subprocess.hpp"

namespace omnislam::testing {

struct ValidatorResult {
  int exit_code = -1;
  std::string output;
};

inline ValidatorResult run_validator(const std::string& node, const std::string& script,
                                     const std::string& mcap_path, const nlohmann::json& expected) {
  ValidatorResult r;
  if (node.empty() || node.find("NOTFOUND") != std::string::npos ||
      !std::filesystem::exists(node)) {
    r.output = "node (Node.js) not found: install nodejs and npm (tools/setup-deps)";
    return r;
  }
  const std::string json_path = mcap_path + ".expected.json";
  std::ofstream(json_path) << expected.dump(1);
  Child c({node, script, mcap_path, json_path}, {}, mcap_path + ".validator.log");
  if (!c.started()) {
    r.output = "cannot start " + node;
    return r;
  }
  r.exit_code = c.wait(std::chrono::seconds(120));
  r.output = c.output();
  return r;
}

}  // namespace omnislam::testing
