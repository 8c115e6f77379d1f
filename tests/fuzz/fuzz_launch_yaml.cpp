// libFuzzer target: the launch file reader (tools/launch/launch_file.cpp
// parse_launch_yaml: vars, ${var} / {camera} substitution, services, restart
// policies), expanded for a 6-camera rig with a LiDAR and one --set.
#include <cstddef>
#include <cstdint>
#include <string>

#include "tools/launch/launch_file.hpp"
#include "tests/fuzz/fuzz_support.hpp"

using namespace omnislam;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bool quiet = (fuzz::quiet(), true);
  (void)quiet;
  launch::LaunchContext context;
  context.vars = {{"dataset", "/data/run1"}};
  context.num_cameras = 6;
  context.has_lidar = true;
  context.launch_dir = "/launch";
  (void)launch::parse_launch_yaml(fuzz::as_text(data, size), "fuzz-launch.yaml", context);
  return 0;
}
