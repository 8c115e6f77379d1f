// A folder of checkerboard images of one camera -> the views of a calibration.
#pragma once

#include <functional>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "common/calib/board.hpp"
#include "common/calib/calibrate.hpp"

namespace omnislam::calib {

struct FolderViews {
  CalibrationInput input;        ///< the views where the board was found
  std::vector<std::string> files;  ///< every image read, sorted
  /// Images without a usable board: file name and the reason.
  std::vector<std::pair<std::string, std::string>> rejected;
  cv::Mat first_image;           ///< grey, for the coverage map's background
};

/// Reads every *.png / *.jpg / *.jpeg of `dir` (sorted by name) as grey and
/// detects the board in each. Errors: the folder is missing or has no
/// images, an image cannot be read, images of different sizes, no board in
/// any image (each image's reason listed). `progress` gets one line per image.
Result<FolderViews> detect_folder(const std::string& dir, const BoardSpec& board,
                                  const DetectOptions& options,
                                  const std::function<void(const std::string&)>& progress = {});

}  // namespace omnislam::calib
