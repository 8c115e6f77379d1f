// Writes a simulated Sequence as an EuRoC/ASL-style dataset folder (layout
// in docs/simulator.md): rig.yaml, camchain.yaml, mav0/cam<i>/{data.csv,
// data/<ns>.png, sensor.yaml}, mav0/lidar0/{data.csv, data/<ns>.bin,
// sensor.yaml}, mav0/state_groundtruth_estimate0/data.csv,
// groundtruth_tum.txt, groundtruth_cam<i>.csv, simulation.yaml.
// data.csv files are appended and flushed after every item, so an
// interrupted run leaves a consistent (shorter) folder.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>

#include "common/core/result.hpp"
#include "fusion/sim/sequence.hpp"

namespace omnislam::sim {

/// Version of the folder layout, written to simulation.yaml.
inline constexpr int kDatasetVersion = 1;

struct DatasetWriteOptions {
  bool depth_maps = false;      ///< also write mav0/cam<i>/depth/<ns>.png (16-bit, range in mm)
  double gt_rate_hz = 100.0;    ///< rate of the rig ground truth files
  /// Extra lines for simulation.yaml (e.g. the command line and preset/scale), "key: value".
  std::vector<std::pair<std::string, std::string>> provenance;
  /// Called after each frame: (frames + scans done, total).
  std::function<void(std::int64_t, std::int64_t)> progress;
  /// Checked between items; when it becomes true writing stops with an error.
  const std::atomic<bool>* stop = nullptr;
};

/// Creates `out_dir` (and parents) and writes the whole sequence.
/// Errors name the file that could not be written.
Status write_dataset(const Sequence& sequence, const std::string& out_dir,
                     const DatasetWriteOptions& options = {});

/// Writes one 8-bit grey PNG (used by the writer; handy for debugging).
Status write_png(const GrayImage& image, const std::string& path);
/// Writes the images side by side (rows of up to `per_row`, each scaled to
/// `tile_width` px wide, 4 px grey gaps): a picture of one rig frame.
Status write_contact_sheet(const std::vector<GrayImage>& images, const std::string& path,
                           int tile_width = 400, int per_row = 3);
/// Writes a 16-bit PNG of a range map in millimetres (0 = none or > 65.534 m).
Status write_range_png_mm(const FloatImage& range, const std::string& path);

}  // namespace omnislam::sim
