// libFuzzer target: a KITTI raw drive (common/dataset/kitti.cpp open_kitti,
// read_kitti_oxts; common/dataset/item_reader.cpp): the calibration text
// files (calib_cam_to_cam, calib_velo_to_cam, calib_imu_to_velo), the
// timestamps files, a velodyne .bin scan, an oxts line. The first input byte
// picks the file (dataset_fixture.hpp), the rest replaces it; every event is
// read.
#include <cstddef>
#include <cstdint>

#include "common/dataset/dataset.hpp"
#include "tests/fuzz/dataset_fixture.hpp"

using namespace omnislam;

namespace {
fuzz::DatasetFixture& fixture() {
  static fuzz::DatasetFixture f("kitti", {
      {"calib_cam_to_cam.txt",
       "calib_time: 09-Jan-2012 13:57:47\n"
       "R_rect_00: 1 0 0 0 1 0 0 0 1\n"
       "P_rect_00: 721.5 0 609.5 0 0 721.5 172.8 0 0 0 1 0\n"
       "S_rect_00: 1242 375\n"
       "P_rect_01: 721.5 0 609.5 -387.5 0 721.5 172.8 0 0 0 1 0\n"
       "S_rect_01: 1242 375\n"},
      {"calib_velo_to_cam.txt",
       "R: 0.007 -0.999 -0.0008 0.0148 0.0009 -0.9998 0.9998 0.0074 0.0148\nT: -0.004 -0.076 -0.271\n"},
      {"calib_imu_to_velo.txt", "R: 1 0 0 0 1 0 0 0 1\nT: -0.81 0.32 -0.80\n"},
      {"image_00/timestamps.txt", "2011-09-26 13:02:25.964389445\n2011-09-26 13:02:26.067700000\n"},
      {"image_01/timestamps.txt", "2011-09-26 13:02:25.964389445\n"},
      {"velodyne_points/timestamps_start.txt", "2011-09-26 13:02:25.912405000\n2011-09-26 13:02:26.016000000\n"},
      {"velodyne_points/data/0000000000.bin", fuzz::scan_bytes(8, 4)},
      {"oxts/timestamps.txt", "2011-09-26 13:02:25.951199337\n2011-09-26 13:02:26.051000000\n"},
      {"oxts/data/0000000000.txt", "49.0153 8.4351 116.4 0.0357 0.0021 -1.9987 7.1 -0.4 0 0 0\n"},
      {"oxts/data/0000000001.txt", "49.0154 8.4352 116.4 0.0357 0.0021 -1.9987 7.1 -0.4 0 0 0\n"},
      {"image_00/data/0000000000.png", fuzz::png_header(1242, 375)},
      {"image_00/data/0000000001.png", fuzz::png_header(1242, 375)},
      {"image_01/data/0000000000.png", fuzz::png_header(1242, 375)},
  });
  return f;
}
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
  dataset::DatasetOptions options;
  options.on_warning = [](const std::string&) {};
  if (auto reader = dataset::open_kitti(f.root().string(), options)) {
    for (int n = 0; n < 10000; ++n) {
      auto e = (*reader)->next();
      if (!e || !*e) break;
    }
  }
  (void)dataset::read_kitti_oxts(f.root().string());
  f.restore(k);
  return 0;
}
