// libFuzzer target: the Kalibr camchain reader (common/camera/rig_io.cpp parse_kalibr_camchain: camera and distortion models, T_cn_cnm1 chains, T_cam_imu).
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
  std::string rig_frame;
  (void)parse_kalibr_camchain(text, "camchain.yaml", {}, &rig_frame);
  return 0;
}
