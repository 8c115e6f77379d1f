// Dataset events <-> contract messages, and whole-dataset conversions
// (what tools/convert and the replayer use).
#pragma once

#include <functional>

#include "common/dataset/contract_mcap.hpp"
#include "common/dataset/dataset.hpp"
#include "common/dataset/euroc_writer.hpp"
#include "common/msg/messages.hpp"

namespace omnislam::dataset {

/// trace.exposure_ns = stamp, trace.frame_seq = frame_seq; no trace stages.
msg::Image to_msg(const ImageEvent& e, std::uint64_t frame_seq, std::uint64_t image_seq,
                  const std::string& camera_name);
msg::PointCloud to_msg(const ScanEvent& e, std::uint64_t frame_seq, std::uint64_t scan_seq);

/// Rig frame numbering: images with the same stamp share a frame; a new
/// image stamp starts the next frame. Scans carry the number of the last
/// frame started (0 before the first image).
class FrameCounter {
 public:
  /// The frame of an image with this stamp.
  std::uint64_t on_image(TimeNs stamp_ns);
  std::uint64_t current() const { return started_ ? frame_ : 0; }

 private:
  bool started_ = false;
  TimeNs stamp_ = 0;
  std::uint64_t frame_ = 0;
};

struct ConvertStats {
  std::uint64_t calibrations = 0, images = 0, scans = 0;
  std::uint64_t image_bytes = 0, scan_points = 0;
};

/// Every event to MCAP on the omnislam topics (topics.hpp), log time =
/// sensor stamp (the calibration: the first data stamp). Images keep their
/// encoding (png/jpeg bytes pass through unchanged).
/// `prepare` (optional) runs on every image before it is written, e.g. a
/// decode to raw pixels (omnislam-convert --image-encoding raw); its error
/// names the problem, the image's source is added here.
Result<ConvertStats> dataset_to_mcap(DatasetReader& in, ContractMcapWriter& out,
                                     const std::function<Status(ImageEvent&)>& prepare = {});

/// Turns a raw image into PNG bytes (the caller brings the codec).
using PngEncoder = std::function<Result<std::vector<std::uint8_t>>(const ImageEvent&)>;
/// Every event to an EuRoC folder; raw images go through `encode` (none: error).
Result<ConvertStats> dataset_to_folder(DatasetReader& in, EurocWriter& out, const PngEncoder& encode);

}  // namespace omnislam::dataset
