// Checkerboard target and its detection in one image (OpenCV).
//
//   BoardSpec        inner corners cols x rows, square side in metres; the
//                    board frame has its origin at the first inner corner,
//                    x along a row (cols), y down the columns, z = 0.
//   detect_board     findChessboardCornersSB (EXHAUSTIVE | ACCURACY), then
//                    optionally cv::cornerSubPix, then checks that reject a view
//                    with a reason: no full board, corners touching the
//                    image border (a partial board), edges too blurred
//                    (estimateChessboardSharpness), too little contrast.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "common/core/result.hpp"

namespace omnislam::calib {

struct BoardSpec {
  int cols = 8;            ///< inner corners along a row
  int rows = 5;            ///< inner corners along a column
  double square_m = 0.03;  ///< side of one square, m

  /// cols, rows >= 2, square_m > 0 and finite; the message names the field.
  Status validate() const;
  /// Corner positions in the board frame, row-major (row r, col c at
  /// (c square_m, r square_m, 0)): the order detect_board returns.
  std::vector<Eigen::Vector3d> points_board() const;
  int num_corners() const { return cols * rows; }
  /// "8x5 inner corners, 0.03 m squares".
  std::string describe() const;
};

struct DetectOptions {
  /// A corner closer than this to the image border rejects the view as a
  /// partial board (px).
  double border_margin_px = 3.0;
  /// Largest average edge rise width (estimateChessboardSharpness, px)
  /// accepted; wider edges are a blurred view. The Theta S frames measure
  /// 1.4-3.9 px.
  double max_edge_width_px = 6.0;
  /// Smallest difference between the average bright and dark levels along
  /// the board's edges (0-255 grey levels).
  double min_contrast = 20.0;
  /// Refine SB's corners with cv::cornerSubPix, the half window
  /// 0.4 x the shortest corner spacing, clamped to [2, max_subpix_half_px].
  bool subpix_refine = false;
  int max_subpix_half_px = 5;
};

struct BoardDetection {
  bool found = false;
  /// Why the view was rejected (empty when found).
  std::string reason;
  /// Pixel positions (OpenCV convention: pixel centres at integers),
  /// row-major like BoardSpec::points_board.
  std::vector<Eigen::Vector2d> corners_px;
  /// Sharpness measure (see DetectOptions); NaN when OpenCV cannot measure
  /// it (then neither it nor the contrast rejects the view).
  double edge_width_px = 0;
  double contrast = 0;  ///< bright minus dark level (NaN: not measured)
};

/// `gray` must be 8-bit single-channel.
BoardDetection detect_board(const cv::Mat& gray, const BoardSpec& board,
                            const DetectOptions& options = {});

}  // namespace omnislam::calib
