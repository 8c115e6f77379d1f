// Relative pose of two calibrated cameras from synchronised views of the
// board: T_cam_i_cam_j (p_cam_i = T_cam_i_cam_j * p_cam_j).
//
//   pair views   moment k of camera i and moment k of camera j are the same
//                instant (the caller matches them, e.g. the k-th image of each
//                folder); only moments where both views are inliers count.
//   initialise   T_ci_board_k * T_cj_board_k^-1 per moment, averaged
//                (rotations by the normalised quaternion mean).
//   refine       T_cam_i_cam_j and one board pose per moment (in camera i),
//                intrinsics fixed, Huber loss on the pixel errors of both
//                cameras' corners (Ceres).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "common/calib/calibrate.hpp"

namespace omnislam::calib {

/// One camera's calibration and, per view, its moment index (-1: none).
struct CameraCalibration {
  const CalibrationInput* input = nullptr;
  const CalibrationResult* result = nullptr;
  std::vector<int> moment;  ///< moment[v] of input->views[v]
};

struct ExtrinsicResult {
  Eigen::Isometry3d T_cam_i_cam_j = Eigen::Isometry3d::Identity();
  int moments = 0;           ///< synchronised moments used
  double rms_px = 0;         ///< both cameras' corners over those moments
  double spread_deg = 0;     ///< largest angle of a per-moment initial rotation from the mean
  double spread_m = 0;       ///< largest distance of a per-moment initial translation from the mean
};

/// Errors: no moment where both cameras see the board (inlier views), the
/// solver failing, and a pair RMS above max(3 x the cameras' own overall
/// RMS, 1 px): no single rigid pose explains the moments (images not
/// synchronised, or the board's corners ordered differently in the two
/// views: a board with a 180-degree symmetry is not told apart).
Result<ExtrinsicResult> calibrate_pair(const CameraCalibration& cam_i,
                                       const CameraCalibration& cam_j, double huber_px = 1.0);

}  // namespace omnislam::calib
