// Anchored refinement (fusion/tracking/anchor.hpp): the alignment of a patch
// against exact affine warps of a real image with a gain and offset, refused
// patches, and the tracker over a zooming sequence with noise, against the
// known warp of every frame.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <map>
#include <vector>

#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>
#include <gtest/gtest.h>

#include "fusion/tracking/anchor.hpp"
#include "tests/tracking/tracking_test_util.hpp"

namespace omnislam::tracking {
namespace {

// Band-limited so that bilinear sampling and cv::warpAffine's cubic
// interpolation agree to well below the errors measured here.
cv::Mat smooth_front() {
  const cv::Mat g = test::read_gray(test::nuscenes("CAM_FRONT").image);
  cv::Mat s;
  cv::GaussianBlur(g, s, cv::Size(0, 0), 1.0);
  return s;
}

// 2x3 affine map (image -> warped image) as Eigen.
struct Affine {
  Eigen::Matrix2d A;
  Eigen::Vector2d t;
  Eigen::Vector2d operator()(const Eigen::Vector2d& p) const { return A * p + t; }
  cv::Mat cv() const {
    return (cv::Mat_<double>(2, 3) << A(0, 0), A(0, 1), t(0), A(1, 0), A(1, 1), t(1));
  }
};

// Scale s and rotation r [rad] about centre c, then a shift.
Affine about(const Eigen::Vector2d& c, double s, double r, const Eigen::Vector2d& shift) {
  Affine m;
  m.A << s * std::cos(r), -s * std::sin(r), s * std::sin(r), s * std::cos(r);
  m.t = c - m.A * c + shift;
  return m;
}

cv::Mat warp(const cv::Mat& img, const Affine& m, double gain, double offset) {
  cv::Mat w;
  cv::warpAffine(img, w, m.cv(), img.size(), cv::INTER_CUBIC, cv::BORDER_REFLECT_101);
  w.convertTo(w, CV_8U, gain, offset);
  return w;
}

std::vector<cv::Point2f> corners(const cv::Mat& img, int margin, std::size_t most) {
  std::vector<cv::KeyPoint> kps;
  cv::FAST(img, kps, 12, true);
  std::sort(kps.begin(), kps.end(), [](const auto& a, const auto& b) { return a.response > b.response; });
  std::vector<cv::Point2f> pts;
  for (const auto& k : kps) {
    if (k.pt.x < margin || k.pt.y < margin || k.pt.x >= img.cols - margin || k.pt.y >= img.rows - margin) continue;
    bool far = true;
    for (const auto& p : pts) far = far && std::hypot(p.x - k.pt.x, p.y - k.pt.y) > 20;
    if (far) pts.push_back(k.pt);
    if (pts.size() >= most) break;
  }
  return pts;
}

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * (v.size() - 1))];
}

TEST(AnchorPatch, AlignsToAnAffineWarpUnderAGainAndOffset) {
  OMNISLAM_NEEDS_TEST_DATA();  // a nuScenes image
  const cv::Mat img = smooth_front();
  const Eigen::Vector2d c(img.cols / 2.0, img.rows / 2.0);
  struct Case {
    double scale, rot_deg, gain, offset;
    double p50_px, p90_px;  // bounds: ~2x the measured (a pure sub-pixel shift is the hardest case for
                            // bilinear sampling: its bias is the same over the whole patch)
  };
  // Up to the default anchor_max_scale's reach and beyond KLT's translation
  // model; gains and offsets that keep the 8-bit range (no clipping).
  for (const Case k : {Case{1.0, 0.0, 1.0, 0.0, 0.15, 0.2}, Case{1.08, 2.0, 0.8, 25.0, 0.06, 0.15},
                       Case{0.92, -4.0, 0.7, 15.0, 0.06, 0.15}, Case{1.2, 6.0, 1.0, 0.0, 0.06, 0.15}}) {
    const Affine m = about(c, k.scale, k.rot_deg * M_PI / 180, Eigen::Vector2d(3.3, -1.7));
    const cv::Mat w = warp(img, m, k.gain, k.offset);
    std::vector<double> err, err_start;
    int tried = 0, converged = 0;
    for (const cv::Point2f& p : corners(img, 60, 150)) {
      AnchorPatch patch;
      if (!patch.create(img, p, 15)) continue;
      const Eigen::Vector2d truth = m(Eigen::Vector2d(p.x, p.y));
      // Started 0.8 px off, with the warp's linear part unknown (identity).
      const cv::Point2f start(static_cast<float>(truth.x() + 0.6), static_cast<float>(truth.y() - 0.53));
      const AnchorPatch::Fit fit = patch.align(w, start, 10, TrackerConfig{}.anchor_epsilon_px);
      ++tried;
      if (!fit.converged || fit.zncc < 0.85) continue;
      ++converged;
      err.push_back(std::hypot(fit.position.x - truth.x(), fit.position.y - truth.y()));
      err_start.push_back(std::hypot(start.x - truth.x(), start.y - truth.y()));
      EXPECT_NEAR(fit.A(0, 0), m.A(0, 0), 0.08) << "scale " << k.scale << " at " << p;
      EXPECT_NEAR(fit.A(1, 0), m.A(1, 0), 0.08) << "scale " << k.scale << " at " << p;
    }
    const double p50 = quantile(err, 0.5), p90 = quantile(err, 0.9), mx = quantile(err, 1.0);
    std::printf("scale %.2f rot %+.0f deg gain %.1f offset %+.0f: %d of %d converged, error p50 %.4f p90 %.4f "
                "max %.4f px\n",
                k.scale, k.rot_deg, k.gain, k.offset, converged, tried, p50, p90, mx);
    ASSERT_GT(tried, 100);
    EXPECT_GE(converged, 0.85 * tried);
    EXPECT_LT(p50, k.p50_px);
    EXPECT_LT(p90, k.p90_px);
    EXPECT_LT(mx, 0.4);
  }
}

TEST(AnchorPatch, RefusesFlatPatchesEdgesAndTheBorder) {
  OMNISLAM_NEEDS_TEST_DATA();  // a nuScenes image
  cv::Mat flat(100, 100, CV_8UC1, cv::Scalar(128));
  AnchorPatch p;
  EXPECT_FALSE(p.create(flat, cv::Point2f(50, 50), 15)) << "flat";
  cv::Mat edge = flat.clone();
  edge.colRange(50, 100).setTo(200);
  cv::GaussianBlur(edge, edge, cv::Size(0, 0), 1.0);
  EXPECT_FALSE(p.create(edge, cv::Point2f(50, 50), 15)) << "a straight edge constrains one direction only";
  const cv::Mat img = smooth_front();
  EXPECT_FALSE(p.create(img, cv::Point2f(5, 300), 15)) << "the patch leaves the image";
  const std::vector<cv::Point2f> pts = corners(img, 60, 1);
  ASSERT_FALSE(pts.empty());
  ASSERT_TRUE(p.create(img, pts[0], 15));
  // Aligning into a different place of the image: no good correlation.
  const AnchorPatch::Fit far = p.align(img, cv::Point2f(pts[0].x + 40, pts[0].y + 40), 10, TrackerConfig{}.anchor_epsilon_px);
  EXPECT_TRUE(!far.converged || far.zncc < 0.85 || std::hypot(far.position.x - pts[0].x - 40,
                                                               far.position.y - pts[0].y - 40) > 1.5);
  // Aligning off the image fails without reading outside it.
  const AnchorPatch::Fit off = p.align(img, cv::Point2f(3, 3), 10, TrackerConfig{}.anchor_epsilon_px);
  EXPECT_FALSE(off.converged);
  EXPECT_EQ(off.zncc, -1);
}

// A camera zooming in on the image (0.6 % per frame about a point off the
// centre, a slow turn and pan) with fresh sensor noise in every frame, 40
// frames of an 800 x 480 crop (the sanitizer build runs these tests too).
// Every track's truth is the exact warp from its first frame.
struct ZoomRun {
  std::vector<double> err_last;  // tracks alive in the last frame, age >= 20
  int anchored = 0, reanchored = 0, unaligned = 0, tracked = 0;
  int reanchored_at_step = 0, unaligned_at_step = 0;  // in the frames with gain != 1
};

ZoomRun run_zoom(TrackerConfig cfg, unsigned seed, const std::function<double(int)>& gain_of_frame) {
  const cv::Rect crop(400, 210, 800, 480);
  const cv::Mat img = smooth_front()(crop).clone();
  const Eigen::Vector2d c(img.cols * 0.45, img.rows * 0.55);
  const Camera full = test::nuscenes("CAM_FRONT").camera;
  std::vector<double> k = full.model().params_vector();  // fx fy cx cy k1 k2 p1 p2
  k[2] -= crop.x;
  k[3] -= crop.y;
  auto model = make_camera_model("pinhole-radtan", k);
  EXPECT_TRUE(model) << model.message();
  ZoomRun r;
  if (!model) return r;
  const Camera camera(*model, img.cols, img.rows);
  constexpr int kFrames = 40;
  cfg.max_live_features = 400;
  auto tracker = Tracker::create(camera, 0, cfg);
  EXPECT_TRUE(tracker) << tracker.message();
  if (!tracker) return r;
  cv::RNG rng(seed);
  std::vector<Affine> frames;
  struct Birth {
    int frame;
    Eigen::Vector2d at;
  };
  std::map<std::uint64_t, Birth> born;
  for (int k = 0; k < kFrames; ++k) {
    frames.push_back(about(c, std::pow(1.006, k), 0.002 * k, Eigen::Vector2d(0.37 * k, -0.21 * k)));
    const double gain = gain_of_frame(k);
    cv::Mat w = warp(img, frames.back(), gain, 0.0);  // saturates at 255 as a sensor does
    cv::Mat n(w.size(), CV_16SC1);
    rng.fill(n, cv::RNG::NORMAL, 0, 2.0);  // sensor noise, sigma 2 grey levels
    cv::Mat w16;
    w.convertTo(w16, CV_16SC1);
    w16 += n;
    w16.convertTo(w, CV_8U);
    auto f = tracker->process(w, k * 100'000'000LL);
    EXPECT_TRUE(f) << f.message();
    if (!f) return r;
    r.anchored += f->counts.anchored;
    r.reanchored += f->counts.reanchored;
    r.unaligned += f->counts.unaligned;
    r.tracked += f->counts.tracked;
    if (gain != 1.0) r.reanchored_at_step += f->counts.reanchored, r.unaligned_at_step += f->counts.unaligned;
    for (const Feature& feat : tracker->live_features()) {
      if (feat.age == 0) born[feat.id] = {k, Eigen::Vector2d(feat.u, feat.v)};
      if (k != kFrames - 1 || feat.age < 20) continue;
      const Birth& b = born.at(feat.id);
      const Affine& m0 = frames[b.frame];
      const Affine& m1 = frames.back();
      const Eigen::Vector2d truth = m1(m0.A.inverse() * (b.at - m0.t));
      r.err_last.push_back((truth - Eigen::Vector2d(feat.u, feat.v)).norm());
    }
  }
  return r;
}

// KLT alone accumulates its per-frame errors, the anchored tracks do not.
TEST(AnchorRefinement, TracksDoNotDriftOverAZoom) {
  OMNISLAM_NEEDS_TEST_DATA();  // a nuScenes image
  const auto constant = [](int) { return 1.0; };
  TrackerConfig on, off;
  ASSERT_TRUE(on.anchor_refinement) << "the default";
  off.anchor_refinement = false;
  for (unsigned seed : {1u, 2u, 3u}) {
    const ZoomRun plain = run_zoom(off, seed, constant), anchor = run_zoom(on, seed, constant);
    const double p50_plain = quantile(plain.err_last, 0.5), p50_anchor = quantile(anchor.err_last, 0.5);
    const double p90_plain = quantile(plain.err_last, 0.9), p90_anchor = quantile(anchor.err_last, 0.9);
    const double max_anchor = quantile(anchor.err_last, 1.0);
    std::printf("seed %u: tracks of 20+ frames in the last frame: KLT %zu, anchored %zu; error p50 %.3f -> %.3f px, "
                "p90 %.3f -> %.3f px, max anchored %.3f px; alignments %d ok, %d re-anchored, of %d tracks\n",
                seed, plain.err_last.size(), anchor.err_last.size(), p50_plain, p50_anchor, p90_plain, p90_anchor,
                max_anchor, anchor.anchored, anchor.reanchored, anchor.tracked);
    ASSERT_GT(plain.err_last.size(), 40u);
    EXPECT_GT(anchor.err_last.size(), 0.8 * plain.err_last.size());
    // Measured (seeds 1-3): p50 0.48-0.52 -> 0.056-0.064 px, p90 0.83-0.93 ->
    // 0.13-0.15 px, max anchored 0.25-0.40 px; ~70 such tracks of each.
    EXPECT_LT(p50_anchor, 0.25 * p50_plain);
    EXPECT_LT(p90_anchor, 0.3 * p90_plain);
    EXPECT_LT(p50_anchor, 0.13);
    EXPECT_LT(max_anchor, 0.8);
    EXPECT_GT(p50_plain, 0.3) << "the sequence no longer makes KLT drift: the test would not see a regression";
    EXPECT_GT(anchor.anchored, 0.9 * anchor.tracked);
  }
}

// An auto-exposure glitch: frames 20 and 21 x2 (highlights saturate),
// then back. With anchor_patience_frames the tracks keep their anchors
// through it; re-anchored at the first failure (patience 0) they lose their
// drift-free history there.
TEST(AnchorRefinement, AnExposureGlitchDoesNotCostTheAnchorsWithPatience) {
  OMNISLAM_NEEDS_TEST_DATA();  // a nuScenes image
  const auto glitch = [](int k) { return k == 20 || k == 21 ? 2.0 : 1.0; };
  TrackerConfig patient, impatient;
  ASSERT_TRUE(patient.anchor_refinement) << "the default";
  impatient.anchor_patience_frames = 0;
  ASSERT_GE(patient.anchor_patience_frames, 2) << "the default patience must cover a two-frame glitch";
  for (unsigned seed : {1u, 2u}) {
    const ZoomRun p = run_zoom(patient, seed, glitch), q = run_zoom(impatient, seed, glitch);
    auto mean = [](const std::vector<double>& v) {
      double sum = 0;
      for (double e : v) sum += e;
      return v.empty() ? NAN : sum / static_cast<double>(v.size());
    };
    std::printf("seed %u: at the glitch re-anchored %d (patience 0) / %d (default), unaligned %d; 20+ frame tracks "
                "in the last frame %zu / %zu, error mean %.4f / %.4f px, p90 %.3f / %.3f px\n",
                seed, q.reanchored_at_step, p.reanchored_at_step, p.unaligned_at_step, q.err_last.size(),
                p.err_last.size(), mean(q.err_last), mean(p.err_last), quantile(q.err_last, 0.9),
                quantile(p.err_last, 0.9));
    // Measured (seeds 1, 2): re-anchored 28 / 25 with patience 0, none with
    // the default, which keeps 48 / 47 anchors through it.
    ASSERT_GT(q.err_last.size(), 20u);
    ASSERT_GT(p.err_last.size(), 20u);
    EXPECT_GT(q.reanchored_at_step, 12) << "the glitch does not make alignments fail: the test would see nothing";
    EXPECT_LE(p.reanchored_at_step, q.reanchored_at_step / 4);
    EXPECT_GT(p.unaligned_at_step, q.reanchored_at_step);
    EXPECT_LE(mean(p.err_last), mean(q.err_last));
  }
}

TEST(AnchorRefinement, ConfigIsValidatedAndReadFromYaml) {
  auto c = TrackerConfig::from_yaml("tracker: {anchor_refinement: false, anchor_window_px: 21, anchor_min_zncc: 0.9}",
                                    "test");
  ASSERT_TRUE(c) << c.message();
  EXPECT_FALSE(c->anchor_refinement) << "the off switch (on by default)";
  EXPECT_EQ(c->anchor_window_px, 21);
  EXPECT_DOUBLE_EQ(c->anchor_min_zncc, 0.9);
  struct Bad {
    const char* yaml;
    const char* key;
  };
  for (const Bad& b : {Bad{"tracker: {anchor_window_px: 16}", "anchor_window_px"},
                       Bad{"tracker: {anchor_window_px: 61}", "anchor_window_px"},
                       Bad{"tracker: {anchor_window_px: 41, border_margin_px: 20, orb_enabled: false}", "anchor_window_px"},
                       Bad{"tracker: {anchor_iterations: 0}", "anchor_iterations"},
                       Bad{"tracker: {anchor_epsilon_px: 0}", "anchor_epsilon_px"},
                       Bad{"tracker: {anchor_min_zncc: 1.5}", "anchor_min_zncc"},
                       Bad{"tracker: {anchor_max_shift_px: 0}", "anchor_max_shift_px"},
                       Bad{"tracker: {anchor_max_scale: 1.0}", "anchor_max_scale"}}) {
    auto r = TrackerConfig::from_yaml(b.yaml, "test");
    ASSERT_FALSE(r) << b.yaml;
    EXPECT_NE(r.message().find(std::string("tracker.") + b.key), std::string::npos) << r.message();
  }
}

}  // namespace
}  // namespace omnislam::tracking
