// Intrinsic calibration of any of our camera models from checkerboard views
// (Ceres; no DDS). docs/calibration.md has the method and every option.
//
//   initialise   the model's neutral shape (no distortion; DS xi 0 and
//                alpha 0.5, EUCM alpha 0.5 beta 1, Mei xi 1: stereographic,
//                which reaches past 180 deg) with the principal point at the
//                image centre and the focal length from a search over
//                0.05-4 x the image width: per view a board pose from a
//                homography fitted to bearings (valid beyond 90 deg), refined
//                on pixels; the focal length with the smallest median
//                per-view RMS wins.
//   fit          intrinsics + one pose per view, Huber loss on pixel errors;
//                then views whose RMS is above outlier_image_factor x the
//                median (and above min_outlier_rms_px) and single corners
//                above outlier_corner_px are removed, and the fit repeated
//                until nothing more is removed.
//   report       per-parameter 1-sigma (Ceres covariance, scaled by the
//                residual variance), per-view RMS, overall RMS.
//
// RMS definition (one, everywhere): per view sqrt(sum |e|^2 / n) over the
// view's corners, e the 2-D pixel error with the view's pose refined on pixel
// errors through the model; overall: the same pooled over the inlier views.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "common/calib/board.hpp"
#include "common/camera/camera.hpp"
#include "common/core/result.hpp"

namespace omnislam::calib {

/// The corners of one image where the board was found.
struct View {
  std::string name;  ///< the image (file name) in messages and reports
  std::vector<Eigen::Vector2d> corners_px;  ///< BoardSpec::points_board order
};

struct CalibrationInput {
  int width = 0, height = 0;  ///< image size, px
  BoardSpec board;
  std::vector<View> views;
};

struct FitOptions {
  std::string model = "double-sphere";  ///< a camera_model_names() entry
  double huber_px = 1.0;                ///< Huber loss scale on pixel errors, px
  double outlier_image_factor = 3.0;    ///< view outlier: RMS > factor x median ...
  double min_outlier_rms_px = 0.5;      ///< ... and RMS > this (px)
  double outlier_corner_px = 3.0;       ///< a single corner's error above this is dropped (px)
  int min_views = 5;                    ///< fewer (inlier) views is an error
  int max_iterations = 200;             ///< Ceres iterations per round
  /// Called with one line per step (initialisation, rounds); may be empty.
  std::function<void(const std::string&)> progress;

  /// Names the bad field.
  Status validate() const;
};

struct ViewResult {
  std::string name;
  /// Over all the view's corners, with the final intrinsics (the pose refit
  /// for an outlier view); NaN when no pose was found through the model.
  double rms_px = 0;
  int corners = 0;         ///< corners of the view
  int corners_used = 0;    ///< corners in the final fit (0 for an outlier view)
  bool outlier = false;
  std::string reason;      ///< why an outlier
  Eigen::Isometry3d T_cam_board = Eigen::Isometry3d::Identity();
};

struct CalibrationResult {
  Camera camera;                        ///< the fitted model, full image size
  std::vector<std::string> param_names;
  std::vector<double> params;
  std::vector<double> sigma;            ///< 1-sigma per parameter (0 if not computable)
  std::vector<ViewResult> views;        ///< in input order
  double overall_rms_px = 0;            ///< inlier views pooled
  int inlier_views = 0;
  int corners = 0;                      ///< corners in the final fit
  std::string covariance_note;          ///< empty, or why sigma is missing
};

/// Fits `options.model`. Errors: bad options, image size, too few views,
/// initialisation failing for the model (e.g. a pinhole model on views
/// beyond 90 deg).
Result<CalibrationResult> calibrate(const CalibrationInput& input, const FitOptions& options);

/// The same per-view and overall RMS for a given camera (e.g. Kalibr's):
/// poses only, the intrinsics fixed; outliers by the same rule. sigma empty.
Result<CalibrationResult> evaluate_camera(const CalibrationInput& input, const Camera& camera,
                                          const FitOptions& options);

/// `b`'s RMS over the views that are inliers in both results of the same
/// input (pooled, every corner of those views), px; `views` receives their
/// count. Compares two cameras on the same frames.
double common_inlier_rms(const CalibrationResult& a, const CalibrationResult& b,
                         int* views = nullptr);

}  // namespace omnislam::calib
