// libFuzzer target: the CamOdoCal camera YAML reader (common/camera/rig_io.cpp parse_camodocal_yaml).
#include <cstddef>
#include <cstdint>
#include <string>

#include "common/camera/rig_io.hpp"
#include "tests/fuzz/fuzz_support.hpp"

using namespace omnislam;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bool quiet = (fuzz::quiet(), true);
  (void)quiet;
  const std::string text = fuzz::as_text(data, size);
  (void)parse_camodocal_yaml(text, "camodocal.yaml");
  return 0;
}
