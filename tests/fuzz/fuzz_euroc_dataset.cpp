// libFuzzer target: an EuRoC/ASL folder (common/dataset/euroc.cpp open_euroc,
// files.cpp read_csv, item_reader.cpp; common/camera/rig_io.cpp
// read_euroc_camera_yaml, read_lidar_camera_yaml, read_yaml_pose): the
// cameras' and the LiDAR's data.csv, a camera's sensor.yaml, lidar_camera.yaml,
// mav0/lidar0/sensor.yaml (read when lidar_camera.yaml is not there: it is
// removed for that case) and a LiDAR .bin scan. The first input byte picks the
// file (dataset_fixture.hpp), the rest replaces it; every event is read.
#include <cstddef>
#include <cstdint>

#include "common/dataset/dataset.hpp"
#include "tests/fuzz/dataset_fixture.hpp"

using namespace omnislam;

namespace {
const char* const kSensorYaml =
    "sensor_type: camera\n"
    "T_BS:\n  cols: 4\n  rows: 4\n  data: [1.0, 0.0, 0.0, 0.1, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0]\n"
    "rate_hz: 20\nresolution: [64, 48]\ncamera_model: pinhole\nintrinsics: [45.0, 45.0, 32.0, 24.0]\n"
    "distortion_model: radial-tangential\ndistortion_coefficients: [-0.28, 0.07, 0.0002, 0.00002]\n";

fuzz::DatasetFixture& fixture() {
  static fuzz::DatasetFixture f("euroc", {
      {"mav0/cam0/data.csv", "#timestamp [ns],filename\n1403636579763555584,1403636579763555584.png\n"
                             "1403636579813555456,1403636579813555456.png\n"},
      {"mav0/cam0/sensor.yaml", kSensorYaml},
      {"mav0/cam1/data.csv", "#timestamp [ns],filename\n1403636579763555584,1403636579763555584.png\n"},
      {"mav0/cam1/sensor.yaml", std::string(kSensorYaml)},
      {"mav0/lidar0/data.csv", "#timestamp [ns],filename\n1403636579760000000,1403636579760000000.bin\n"},
      {"mav0/lidar0/data/1403636579760000000.bin", fuzz::scan_bytes(8, 5)},
      {"lidar_camera.yaml", "camera: cam0\nT_cam_lidar:\n  - [0, -1, 0, 0.05]\n  - [0, 0, -1, 0.1]\n"
                            "  - [1, 0, 0, -0.2]\n  - [0, 0, 0, 1]\n"},
      {"mav0/lidar0/sensor.yaml", "sensor_type: lidar\nT_BS:\n  cols: 4\n  rows: 4\n"
                                  "  data: [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0.3, 0, 0, 0, 1]\n"},
      {"mav0/cam0/data/1403636579763555584.png", fuzz::png_header(64, 48)},
      {"mav0/cam0/data/1403636579813555456.png", fuzz::png_header(64, 48)},
      {"mav0/cam1/data/1403636579763555584.png", fuzz::png_header(64, 48)},
  });
  return f;
}
constexpr std::size_t kLidarCameraYaml = 6, kLidarSensorYaml = 7;
}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  fuzz::quiet();
  (void)fixture();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  auto& f = fixture();
  if (size < 1) return 0;
  const std::size_t k = data[0] % f.size();
  f.replace(k, {data + 1, size - 1});
  if (k == kLidarSensorYaml) f.remove(kLidarCameraYaml);
  dataset::DatasetOptions options;
  options.on_warning = [](const std::string&) {};
  if (auto reader = dataset::open_euroc(f.root().string(), options)) {
    for (int n = 0; n < 10000; ++n) {
      auto e = (*reader)->next();
      if (!e || !*e) break;
    }
  }
  f.restore(k);
  if (k == kLidarSensorYaml) f.restore(kLidarCameraYaml);
  return 0;
}
