// libFuzzer target: the config section readers, picked by the first input
// byte, the rest being the YAML text: TrackerConfig::from_yaml (tracker:),
// BudgetConfig::from_yaml (budget:), parse_depth_config (depth:),
// TransportConfig::from_yaml_file (transport:, through an in-memory file).
// Not here: the optimiser: section (fusion/estimation/odometry_config.cpp
// needs the estimator library with Ceres, minutes of sanitizer build).
#include <cstddef>
#include <cstdint>
#include <string>

#include "common/transport/config.hpp"
#include "fusion/budget/budget_config.hpp"
#include "fusion/depth/depth_config.hpp"
#include "fusion/tracking/tracker_config.hpp"
#include "tests/fuzz/fuzz_support.hpp"

using namespace omnislam;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bool quiet = (fuzz::quiet(), true);
  (void)quiet;
  static fuzz::MemFile file;
  if (size < 1) return 0;
  const std::string text = fuzz::as_text(data + 1, size - 1);
  switch (data[0] % 4) {
    case 0: (void)tracking::TrackerConfig::from_yaml(text, "fuzz.yaml"); break;
    case 1: (void)budget::BudgetConfig::from_yaml(text, "fuzz.yaml"); break;
    case 2: (void)depth::parse_depth_config(text, "fuzz.yaml"); break;
    case 3: (void)transport::TransportConfig::from_yaml_file(file.write({data + 1, size - 1})); break;
  }
  return 0;
}
