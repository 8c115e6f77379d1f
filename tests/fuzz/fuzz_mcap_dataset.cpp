// libFuzzer target: an MCAP file as a dataset (common/dataset/mcap_dataset.cpp,
// contract_mcap.cpp): the channel and schema checks, the CDR decode of every
// omnislam message (RigCalibration, Image, PointCloud) and of the ROS 2
// messages (sensor_msgs Image, CompressedImage, PointCloud2, CameraInfo), the
// image header guard; every event is read, then rewound and read again.
// The rig poses of the same file as an evaluated trajectory
// (common/eval/mcap_poses.cpp) too.
#include <cstddef>
#include <cstdint>

#include "common/dataset/dataset.hpp"
#include "common/eval/mcap_poses.hpp"
#include "tests/fuzz/fuzz_support.hpp"

using namespace omnislam;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static fuzz::MemFile file;
  static const bool quiet = (fuzz::quiet(), true);
  (void)quiet;
  const std::string& path = file.write({data, size});
  dataset::DatasetOptions options;
  options.on_warning = [](const std::string&) {};
  if (auto reader = dataset::open_mcap(path, options)) {
    auto& r = **reader;
    for (int pass = 0; pass < 2; ++pass) {
      for (int n = 0; n < 100000; ++n) {
        auto e = r.next();
        if (!e || !*e) break;
        (void)dataset::event_stamp(**e);
      }
      if (!r.rewind()) break;
    }
  }
  (void)eval::read_mcap_rig_poses(path);
  return 0;
}
