// Writes events as an EuRoC/ASL folder (the layout open_euroc reads):
// rig.yaml (+ camchain.yaml when Kalibr can express the rig),
// mav0/cam<i>/data.csv + data/<ns>.png, mav0/lidar0/data.csv + data/<ns>.bin
// (float32 x y z intensity time [s since the scan stamp]).
#pragma once

#include <fstream>
#include <map>
#include <memory>
#include <string>

#include "common/dataset/dataset.hpp"

namespace omnislam::dataset {

class EurocWriter {
 public:
  static Result<std::unique_ptr<EurocWriter>> create(const std::string& root);
  ~EurocWriter();
  /// Images must be encoded (png or jpeg): their bytes are written as they are.
  Status write(const Event& e);
  Status close();

 private:
  explicit EurocWriter(std::string root) : root_(std::move(root)) {}
  Result<std::ofstream*> csv_for(const std::string& sensor);
  std::string root_;
  std::map<std::string, std::unique_ptr<std::ofstream>> csv_;
};

}  // namespace omnislam::dataset
