// Anchored refinement of a track (TrackerConfig::anchor_refinement): each
// feature keeps the patch of its first appearance (its anchor), and after the
// frame-to-frame KLT its position is refined by aligning that patch to the
// current image with an affine warp (inverse compositional Lucas-Kanade, Baker
// & Matthews 2004) and a gain/offset that are projected out (Hager &
// Belhumeur 1998), so the alignment maximises the zero-mean normalised cross
// correlation. Frame-to-frame KLT errors add up like a random walk over a
// track's life; against the anchor they do not (docs/tracker.md, "Anchored
// refinement").
//
// Images are CV_8UC1 (pyramid level 0); positions in pixels, OpenCV
// convention (0,0) = centre of the top-left pixel.
#pragma once

#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace omnislam::tracking {

/// A feature's first appearance, ready for alignment. The warp maps template
/// coordinates x (pixels relative to the patch centre) to image pixels:
/// p = A x + t; `A` is the current estimate (identity at creation).
class AnchorPatch {
 public:
  /// Samples the (side x side) patch centred on `at` in `image` (bilinear) and
  /// precomputes the alignment's steepest-descent images and Hessian. Returns
  /// false when the patch (plus its one-pixel gradient border) leaves the
  /// image, has no texture (its grey-level standard deviation < 1), or its
  /// gradients do not constrain all six warp parameters.
  /// = capture() + prepare().
  bool create(const cv::Mat& image, cv::Point2f at, int side);
  /// The cheap half of create(): only samples the patch (false when it leaves
  /// the image). The precomputation waits for prepare(), so a feature that is
  /// lost before its first alignment (at 6 Hz on a full-size camera the
  /// forward-backward check drops ~370 of ~780 tracks per frame, most of the
  /// ~450 corners detected per frame are new ones) never pays for it.
  bool capture(const cv::Mat& image, cv::Point2f at, int side);
  /// Precomputes the alignment from the captured patch, once; false when the
  /// patch is unusable (no texture, or an edge: see create()), also on later
  /// calls. align() requires a prepared patch.
  bool prepare();

  struct Fit {
    bool converged = false;   ///< the last update moved the centre by < epsilon_px
    int iterations = 0;
    double zncc = -1;         ///< normalised correlation before the last step, -1..1 (-1 = not evaluated)
    cv::Point2f position;     ///< where the patch centre lies in `image`
    Eigen::Matrix2d A = Eigen::Matrix2d::Identity();  ///< the warp's linear part at the result
  };
  /// Aligns the patch to `image` starting at `initial` with the current A,
  /// until a step moves the centre by < `epsilon_px` (converged) or after
  /// `max_iterations` (TrackerConfig::anchor_iterations / anchor_epsilon_px).
  /// The result is not stored: accept() it when it passes the caller's checks.
  Fit align(const cv::Mat& image, cv::Point2f initial, int max_iterations, double epsilon_px) const;
  void accept(const Fit& fit) {
    A_ = fit.A;
    failures_ = 0;
  }
  /// Counts a failed alignment; returns the failures in a row.
  int fail() { return ++failures_; }

  const Eigen::Matrix2d& A() const { return A_; }
  int side() const { return side_; }

 private:
  /// The patch warped by (A, t) lies inside `image` (bilinear support included).
  bool inside_warp(const cv::Mat& image, const Eigen::Matrix2d& A, const Eigen::Vector2d& t) const;

  int side_ = 0;           ///< > 0 once prepared
  int captured_side_ = 0;  ///< > 0 while `raw_` holds a captured patch not yet prepared
  std::vector<float> raw_;  ///< the captured (side + 2)^2 samples, until prepare()
  std::vector<float> template_;  ///< zero mean, unit standard deviation, row-major side x side
  std::vector<float> sd_;        ///< steepest-descent images, 6 per pixel, projected off {1, template}
  Eigen::Matrix<double, 6, 6> h_inv_ = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix2d A_ = Eigen::Matrix2d::Identity();
  int failures_ = 0;  ///< failed alignments in a row
};

}  // namespace omnislam::tracking
