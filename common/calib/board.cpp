#include "common/calib/board.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace omnislam::calib {

Status BoardSpec::validate() const {
  if (cols < 2 || rows < 2)
    return fail(fmt::format("board: needs at least 2x2 inner corners, got {}x{}", cols, rows));
  if (cols == rows)
    return fail(fmt::format("board: {}x{} is square: its orientation is ambiguous; use a board "
                            "with different counts of inner corners",
                            cols, rows));
  if (!(square_m > 0) || !std::isfinite(square_m))
    return fail(fmt::format("board: square size must be a finite length > 0 m, got {}", square_m));
  return ok_status();
}

std::vector<Eigen::Vector3d> BoardSpec::points_board() const {
  std::vector<Eigen::Vector3d> p;
  p.reserve(num_corners());
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) p.emplace_back(c * square_m, r * square_m, 0.0);
  return p;
}

std::string BoardSpec::describe() const {
  return fmt::format("{}x{} inner corners, {} m squares", cols, rows, square_m);
}

BoardDetection detect_board(const cv::Mat& gray, const BoardSpec& board,
                            const DetectOptions& options) {
  BoardDetection d;
  if (gray.empty() || gray.type() != CV_8UC1) {
    d.reason = "not an 8-bit grey image";
    return d;
  }
  std::vector<cv::Point2f> pts;
  const cv::Size size(board.cols, board.rows);
  const int flags = cv::CALIB_CB_EXHAUSTIVE | cv::CALIB_CB_ACCURACY;
  if (!cv::findChessboardCornersSB(gray, size, pts, flags) ||
      static_cast<int>(pts.size()) != board.num_corners()) {
    d.reason = fmt::format("no full {}x{} board found", board.cols, board.rows);
    return d;
  }
  const double m = options.border_margin_px;
  for (const auto& p : pts) {
    if (p.x < m || p.y < m || p.x > gray.cols - 1 - m || p.y > gray.rows - 1 - m) {
      d.reason = fmt::format("partial board: a corner at ({:.1f}, {:.1f}) is within {} px of the "
                             "image border",
                             p.x, p.y, m);
      return d;
    }
  }
  // OpenCV returns 9999 when it cannot measure the edges (seen on sharp
  // Theta S views of a strongly tilted board): not measurable, not blurred.
  const cv::Scalar sharp = cv::estimateChessboardSharpness(gray, size, pts);
  const bool measured = sharp[0] < 9998;
  d.edge_width_px = measured ? sharp[0] : std::numeric_limits<double>::quiet_NaN();
  d.contrast = measured ? sharp[2] - sharp[1] : std::numeric_limits<double>::quiet_NaN();
  if (measured && !(d.edge_width_px <= options.max_edge_width_px)) {
    d.reason = fmt::format("blurred: edges {:.2f} px wide (limit {} px)", d.edge_width_px,
                           options.max_edge_width_px);
    return d;
  }
  if (measured && !(d.contrast >= options.min_contrast)) {
    d.reason = fmt::format("too little contrast: {:.1f} grey levels (limit {})", d.contrast,
                           options.min_contrast);
    return d;
  }
  if (options.subpix_refine) {
    double spacing = 1e9;
    for (int r = 0; r < board.rows; ++r)
      for (int c = 0; c < board.cols; ++c) {
        const cv::Point2f& p = pts[r * board.cols + c];
        if (c + 1 < board.cols) spacing = std::min(spacing, double(cv::norm(p - pts[r * board.cols + c + 1])));
        if (r + 1 < board.rows) spacing = std::min(spacing, double(cv::norm(p - pts[(r + 1) * board.cols + c])));
      }
    const int half = std::clamp(static_cast<int>(0.4 * spacing), 2, std::max(2, options.max_subpix_half_px));
    cv::cornerSubPix(gray, pts, cv::Size(half, half), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-5));
  }
  for (const auto& p : pts) d.corners_px.emplace_back(p.x, p.y);
  d.found = true;
  return d;
}

}  // namespace omnislam::calib
