// A dataset as a calibration plus a time-sorted list of files (internal):
// the folder readers (EuRoC, KITTI) build the list, this class loads each
// file when its turn comes and checks it.
#pragma once

#include <functional>

#include "common/dataset/dataset.hpp"

namespace omnislam::dataset::detail {

struct Item {
  TimeNs stamp_ns = 0;
  int camera_index = -1;  ///< >= 0: image of that camera; -1: LiDAR scan
  std::string path;       ///< file to load
  std::string where;      ///< "data.csv:12" for messages
};

/// Per-point float32 records of a LiDAR .bin file: fields per point and which
/// of them is the time [s] (-1: none).
struct ScanLayout {
  int floats_per_point = 5;  ///< EuRoC (ours): x y z intensity time; KITTI: x y z reflectance
  int time_field = 4;
};

class ItemReader : public DatasetReader {
 public:
  ItemReader(DatasetOptions options, std::string description, CalibrationEvent calibration,
             std::vector<Item> items, ScanLayout layout);
  Result<std::optional<Event>> next() override;
  Status rewind() override;
  std::string description() const override { return description_; }
  /// Reports a problem found while listing the files.
  void report(const std::string& message) { warn(message); }

 private:
  std::optional<Event> load(const Item& item);
  std::string description_;
  CalibrationEvent calibration_;
  std::vector<Item> items_;
  ScanLayout layout_;
  std::size_t next_ = 0;
  bool calibration_sent_ = false;
};

/// Sorts items by (stamp, camera first by index, LiDAR last); drops repeated
/// stamps of the same sensor and reports them and stamps out of order
/// (`file_of` names the list a sensor came from).
std::vector<Item> sort_items(std::vector<Item> items, const std::function<void(const std::string&)>& warn);

}  // namespace omnislam::dataset::detail
