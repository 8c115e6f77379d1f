// Outputs of a calibration: the side-by-side table, the coverage heat map and
// the rig files (our rig YAML, Kalibr camchain YAML).
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "common/calib/calibrate.hpp"
#include "common/camera/rig.hpp"

namespace omnislam::calib {

/// One column of the side-by-side table: a label and a result.
struct Column {
  std::string label;
  const CalibrationResult* result = nullptr;
};

/// Parameters (value +- 1-sigma), overall RMS, inlier views and the per-view
/// RMS, one column per result; rows by parameter name, in first-seen order.
std::string format_side_by_side(const std::vector<Column>& columns);

/// Coverage of the image by the inlier views' corners: counts on a grid of
/// `cell_px` cells, smoothed, as a colour map (dark blue: none, red: most)
/// blended over `background` (grey, same size; may be empty). `covered`
/// receives the fraction of cells within 2 cells of a corner.
cv::Mat coverage_heat_map(const CalibrationInput& input, const CalibrationResult& result,
                          const cv::Mat& background, int cell_px = 16,
                          double* covered = nullptr);

/// Writes `image` as PNG; errors name the path.
Status write_png(const cv::Mat& image, const std::string& path);

/// A rig of the results, one camera each (named by camera_names, else
/// cam<i>), T_rig_cam identity (intrinsics only).
Rig rig_of(const std::vector<std::string>& camera_names,
           const std::vector<const CalibrationResult*>& results);

}  // namespace omnislam::calib
