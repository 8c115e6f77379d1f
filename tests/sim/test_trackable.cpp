// The images are trackable, checked with OpenCV as the independent tool:
// FAST finds a healthy number of corners in every image, and pyramidal KLT
// between consecutive frames mostly succeeds and its flow agrees with the
// flow predicted from the ground truth (range map + the two camera poses,
// projected through the camera model).
#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>
#include <opencv2/features2d.hpp>
#include <opencv2/video/tracking.hpp>

#include "fusion/sim/presets.hpp"
#include "fusion/sim/sequence.hpp"

namespace omnislam::sim {
namespace {

cv::Mat as_mat(const GrayImage& img) {
  return cv::Mat(img.height, img.width, CV_8UC1, const_cast<std::uint8_t*>(img.pixels.data()));
}

// A 640x480 pinhole camera looking forward (EuRoC-like focal length).
SimRig pinhole_rig() {
  SimRig r = *make_preset("stereo_pinhole", 1.0);
  r.rig.cameras.resize(1);
  auto m = make_camera_model("pinhole-radtan", {420, 420, 319.5, 239.5, -0.05, 0.01, 0, 0, 0});
  r.rig.cameras[0].camera = Camera(*m, 640, 480);
  r.rig.lidar.reset();
  return r;
}

constexpr double kMaxFlowPx = 40.0;

struct TrackStats {
  int corners_min = 1 << 30;
  int tracked = 0, succeeded = 0, within_2px = 0;
  std::vector<double> errors;
};

// Depth continuous around (u, v) (not on an object's silhouette).
bool smooth_range(const FloatImage& r, int u, int v, int radius = 3) {
  const float c = r.at(u, v);
  if (!std::isfinite(c)) return false;
  for (int dv = -radius; dv <= radius; ++dv) {
    for (int du = -radius; du <= radius; ++du) {
      const int x = u + du, y = v + dv;
      if (x < 0 || y < 0 || x >= r.width || y >= r.height) return false;
      const float q = r.at(x, y);
      if (!std::isfinite(q) || std::fabs(q - c) > 0.05f * c) return false;
    }
  }
  return true;
}

TrackStats track(const Sequence& seq, int camera, const std::vector<std::int64_t>& frames) {
  TrackStats st;
  const Camera& cam = seq.rig().rig.cameras[camera].camera;
  auto fast = cv::FastFeatureDetector::create(20, true);
  for (std::int64_t k : frames) {
    const Frame a = seq.frame(k, true), b = seq.frame(k + 1, true);
    const cv::Mat ia = as_mat(a.images[camera]), ib = as_mat(b.images[camera]);
    std::vector<cv::KeyPoint> kps;
    fast->detect(ia, kps);
    st.corners_min = std::min(st.corners_min, static_cast<int>(kps.size()));
    // Keep corners on smooth surfaces whose predicted position is visible
    // (same range there in the next frame: not occluded) and inside the image.
    std::vector<cv::Point2f> p0, predicted;
    const Eigen::Isometry3d T_b_a = b.T_world_cam[camera].inverse() * a.T_world_cam[camera];
    for (const auto& kp : kps) {
      const int u = static_cast<int>(std::lround(kp.pt.x)), v = static_cast<int>(std::lround(kp.pt.y));
      if (!smooth_range(a.ranges[camera], u, v)) continue;
      Eigen::Vector3d bearing;
      if (!cam.unproject(Eigen::Vector2d(u, v), &bearing)) continue;
      const Eigen::Vector3d p_b = T_b_a * (a.ranges[camera].at(u, v) * bearing);
      Eigen::Vector2d uv;
      if (!cam.project(p_b, &uv)) continue;
      const int ub = static_cast<int>(std::lround(uv.x())), vb = static_cast<int>(std::lround(uv.y()));
      if (ub < 12 || vb < 12 || ub >= cam.width() - 12 || vb >= cam.height() - 12) continue;
      const float rb = b.ranges[camera].at(ub, vb);
      if (!std::isfinite(rb) || std::fabs(rb - p_b.norm()) > 0.03 * p_b.norm()) continue;
      // Within the capture range of a 3-level pyramid with 21 px windows.
      if ((uv - Eigen::Vector2d(u, v)).norm() > kMaxFlowPx) continue;
      p0.emplace_back(u, v);
      predicted.emplace_back(uv.x(), uv.y());
    }
    if (p0.size() > 400) {  // keep the test fast: an even subsample
      std::vector<cv::Point2f> q0, qp;
      for (std::size_t i = 0; i < p0.size(); i += p0.size() / 400 + 1) {
        q0.push_back(p0[i]);
        qp.push_back(predicted[i]);
      }
      p0.swap(q0);
      predicted.swap(qp);
    }
    std::vector<cv::Point2f> p1;
    std::vector<unsigned char> status;
    std::vector<float> err;
    cv::calcOpticalFlowPyrLK(ia, ib, p0, p1, status, err, cv::Size(21, 21), 3,
                             cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 0.01));
    for (std::size_t i = 0; i < p0.size(); ++i) {
      ++st.tracked;
      if (!status[i]) continue;
      ++st.succeeded;
      st.errors.push_back(std::hypot(p1[i].x - predicted[i].x, p1[i].y - predicted[i].y));
      if (st.errors.back() < 2.0) ++st.within_2px;
    }
  }
  return st;
}

double median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

void expect_trackable(const SequenceOptions& o, int camera, int min_corners) {
  auto seq = Sequence::create(o);
  ASSERT_TRUE(seq) << seq.message();
  const TrackStats st = track(*seq, camera, {4, 13, 27});
  EXPECT_GE(st.corners_min, min_corners);
  ASSERT_GT(st.tracked, 300);
  // Success = KLT reports the point found AND it is within 2 px of the
  // ground-truth flow (a wrong convergence does not count).
  const double success = static_cast<double>(st.within_2px) / st.tracked;
  EXPECT_GE(success, 0.8);
  const double med = median(st.errors);
  EXPECT_LT(med, 0.5);
  std::vector<double> e = st.errors;
  std::sort(e.begin(), e.end());
  std::printf("camera %d: FAST corners >= %d, KLT status ok %d, ok and within 2 px of GT %d of %d (%.1f %%), flow error vs GT median %.3f px, "
              "90 %% %.3f px\n",
              camera, st.corners_min, st.succeeded, st.within_2px, st.tracked, 100 * success, med, e[e.size() * 9 / 10]);
}

TEST(Trackable, PinholeFastCornersAndKltFlowMatchGroundTruth) {
  SequenceOptions o;
  o.rig = pinhole_rig();
  o.duration_s = 3.0;
  o.seed = 2;
  o.render.noise_sigma = 2.0;
  expect_trackable(o, 0, 300);
}

TEST(Trackable, FisheyeFastCornersAndKltFlowMatchGroundTruth) {
  SequenceOptions o;
  o.rig = *make_preset("theta_dual", 0.667);  // 640x640
  o.rig.rig.lidar.reset();
  // A hand-held / slow platform: a 190-degree lens sees the ground right
  // beside the rig, where a car's speed gives flows far beyond KLT's reach.
  o.speed_mps = 3.0;
  o.camera_rate_hz = 20.0;
  o.duration_s = 2.0;
  o.seed = 3;
  o.render.noise_sigma = 2.0;
  o.render.vignetting = true;
  expect_trackable(o, 0, 300);
  expect_trackable(o, 1, 300);
}

}  // namespace
}  // namespace omnislam::sim
