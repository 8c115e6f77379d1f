// Leave-one-out on real LiDAR + camera samples (../shared/data): FAST corners
// (OpenCV) get depth from 4/5 of the scan; each depth is compared with the
// held-out fifth of the points nearest the same bearing (points the fit
// never saw). Sources: nuScenes v1.0-mini (CC BY-NC-SA 4.0, tests only) and
// PJLab-ADG/SensorsCalibration (Apache-2.0); see ../shared/data/README.md.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iostream>
#include <sstream>

#include <nlohmann/json.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>

#include "common/camera/camera_model.hpp"
#include "fusion/depth/depth_registrar.hpp"
#include "tests/support/test_data.hpp"

namespace omnislam::depth {
namespace {

const std::string kData = ::omnislam::test::test_data_dir();
constexpr TimeNs kStamp = 1'532'402'927'647'951'000;
constexpr std::size_t kHoldOutEvery = 5;
constexpr int kMaxFeatures = 600;

Eigen::Matrix4d matrix4(const nlohmann::json& j) {
  Eigen::Matrix4d m;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m(r, c) = j.at(r).at(c).get<double>();
  return m;
}

Eigen::Isometry3d isometry(const Eigen::Matrix4d& m) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  // Re-orthonormalise the stored rotation (float precision in the files).
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(m.topLeftCorner<3, 3>(), Eigen::ComputeFullU | Eigen::ComputeFullV);
  T.linear() = svd.matrixU() * svd.matrixV().transpose();
  T.translation() = m.topRightCorner<3, 1>();
  return T;
}

/// FAST corners (OpenCV), the strongest kMaxFeatures, as unit bearings.
std::vector<Eigen::Vector3f> fast_bearings(const cv::Mat& gray, const Camera& cam) {
  std::vector<cv::KeyPoint> kps;
  cv::FAST(gray, kps, 20, true);
  std::sort(kps.begin(), kps.end(), [](const auto& a, const auto& b) { return a.response > b.response; });
  std::vector<Eigen::Vector3f> out;
  for (const auto& k : kps) {
    Eigen::Vector3d b;
    if (!cam.unproject(Eigen::Vector2d(k.pt.x, k.pt.y), &b)) continue;
    out.push_back(b.cast<float>());
    if (static_cast<int>(out.size()) >= kMaxFeatures) break;
  }
  return out;
}

struct LooResult {
  std::size_t features = 0, with_depth = 0, compared = 0;
  std::string statuses;
  double median_rel = 0, p90_rel = 0;
  double fraction() const { return features ? double(with_depth) / features : 0; }
};

/// Registers `bearings` with the kept points and compares with the held-out ones.
LooResult leave_one_out(const Rig& rig, int camera, const std::vector<Eigen::Vector3f>& p_lidar,
                        const std::vector<std::uint16_t>& ring, const std::vector<Eigen::Vector3f>& bearings,
                        const DepthConfig& config) {
  LidarScan kept;
  kept.stamp_ns = kStamp;
  std::vector<Eigen::Vector3f> held;
  for (std::size_t i = 0; i < p_lidar.size(); ++i) {
    if (i % kHoldOutEvery == 0) {
      held.push_back(p_lidar[i]);
      continue;
    }
    kept.p_lidar.push_back(p_lidar[i]);
    if (!ring.empty()) kept.ring.push_back(ring[i]);
  }
  auto reg = DepthRegistrar::create(config, rig);
  EXPECT_TRUE(reg.ok()) << reg.message();
  EXPECT_TRUE((*reg)->add_scan(kept).ok());
  auto res = (*reg)->register_features(camera, kStamp, bearings);
  EXPECT_TRUE(res.ok()) << res.message();
  // Held-out points in the camera.
  const Eigen::Isometry3d T_cam_lidar = rig.cameras[camera].T_rig_cam.inverse() * rig.lidar->T_rig_lidar;
  std::vector<Eigen::Vector3d> held_cam;
  for (const auto& p : held) {
    const Eigen::Vector3d q = T_cam_lidar * p.cast<double>();
    if (q.z() > 0 && q.norm() > config.min_range_m) held_cam.push_back(q);
  }
  LooResult r;
  r.features = bearings.size();
  int hist[kNumDepthStatus] = {};
  for (const auto& d : res->depths) ++hist[static_cast<int>(d.status)];
  for (int k = 0; k < kNumDepthStatus; ++k)
    if (hist[k]) r.statuses += std::string(to_string(static_cast<DepthStatus>(k))) + "=" + std::to_string(hist[k]) + " ";
  // For every feature with depth, the held-out points within the
  // neighbourhood radius of its bearing (each point once); the depth model
  // is then evaluated at each point's own bearing and compared with the
  // point's measured range.
  std::vector<Eigen::Vector3f> probe;
  std::vector<double> probe_range;
  std::vector<char> used(held_cam.size(), 0);
  const double cos_match = std::cos(res->radius_rad);
  for (std::size_t i = 0; i < bearings.size(); ++i) {
    const FeatureDepth& d = res->depths[i];
    if (d.status != DepthStatus::kOk) continue;
    ++r.with_depth;
    const Eigen::Vector3d b = bearings[i].cast<double>();
    for (std::size_t k = 0; k < held_cam.size(); ++k) {
      const Eigen::Vector3d& q = held_cam[k];
      if (used[k] || b.dot(q) / q.norm() <= cos_match) continue;
      used[k] = 1;
      probe.push_back(q.normalized().cast<float>());
      probe_range.push_back(q.norm());
    }
  }
  auto at_held = (*reg)->register_features(camera, kStamp, probe);
  EXPECT_TRUE(at_held.ok());
  std::vector<double> rel;
  for (std::size_t k = 0; k < probe.size(); ++k) {
    const FeatureDepth& d = at_held->depths[k];
    if (d.status == DepthStatus::kOk) rel.push_back(std::abs(d.range_m - probe_range[k]) / probe_range[k]);
  }
  r.compared = rel.size();
  if (!rel.empty()) {
    std::sort(rel.begin(), rel.end());
    r.median_rel = rel[rel.size() / 2];
    r.p90_rel = rel[rel.size() * 9 / 10];
  }
  return r;
}

TEST(DepthRealData, NuScenesSixCamerasLeaveOneOut) {
  OMNISLAM_NEEDS_TEST_DATA();
  const std::string dir = kData + "/nuscenes_frame/";
  std::ifstream jf(dir + "frame.json");
  ASSERT_TRUE(jf.good()) << dir << "frame.json";
  const nlohmann::json frame = nlohmann::json::parse(jf);
  // LiDAR: float32 x, y, z, intensity, ring.
  std::ifstream bf(dir + frame["lidar"]["file"].get<std::string>(), std::ios::binary);
  ASSERT_TRUE(bf.good());
  std::vector<float> raw;
  bf.seekg(0, std::ios::end);
  const std::size_t size = static_cast<std::size_t>(bf.tellg());
  bf.seekg(0);
  raw.assign(size / sizeof(float), 0);
  bf.read(reinterpret_cast<char*>(raw.data()), static_cast<std::streamsize>(raw.size() * sizeof(float)));
  ASSERT_EQ(raw.size() % 5, 0u);
  std::vector<Eigen::Vector3f> p_lidar;
  std::vector<std::uint16_t> ring;
  for (std::size_t i = 0; i + 4 < raw.size(); i += 5) {
    p_lidar.emplace_back(raw[i], raw[i + 1], raw[i + 2]);
    ring.push_back(static_cast<std::uint16_t>(raw[i + 4]));
  }
  ASSERT_EQ(p_lidar.size(), 34688u);

  Rig rig;
  rig.lidar = RigLidar{"LIDAR_TOP", Eigen::Isometry3d::Identity()};  // rig frame = LiDAR frame
  std::vector<std::vector<Eigen::Vector3f>> bearings;
  for (const auto& [name, cam] : frame["cameras"].items()) {
    const cv::Mat gray = cv::imread(dir + cam["img_path"].get<std::string>(), cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(gray.empty()) << name;
    const auto& K = cam["cam2img"];
    auto model = make_camera_model("pinhole-radtan", {K[0][0].get<double>(), K[1][1].get<double>(), K[0][2].get<double>(),
                                                      K[1][2].get<double>(), 0, 0, 0, 0});
    ASSERT_TRUE(model.ok()) << model.message();
    RigCamera rc;
    rc.name = name;
    rc.camera = Camera(*model, gray.cols, gray.rows);
    rc.T_rig_cam = isometry(matrix4(cam["lidar2cam"])).inverse();
    bearings.push_back(fast_bearings(gray, rc.camera));
    rig.cameras.push_back(rc);
  }
  ASSERT_EQ(rig.cameras.size(), 6u);
  std::size_t features = 0, with_depth = 0;
  std::vector<double> medians;
  for (int c = 0; c < 6; ++c) {
    const LooResult r = leave_one_out(rig, c, p_lidar, ring, bearings[c], DepthConfig{});
    std::cout << "nuscenes " << rig.cameras[c].name << ": " << r.features << " FAST features, " << r.with_depth
              << " with depth (" << 100 * r.fraction() << " %), " << r.compared << " compared, median rel error "
              << 100 * r.median_rel << " %, p90 " << 100 * r.p90_rel << " % [" << r.statuses << "]\n";
    features += r.features;
    with_depth += r.with_depth;
    ASSERT_GT(r.compared, 10u) << rig.cameras[c].name;
    medians.push_back(r.median_rel);
    // Measured (2026-12-18): medians 0.07-0.23 %, p90 0.98-2.6 % per camera
    // (before the nearest-layer rule and the edge test: p90 31-68 % on five
    // of six cameras, one depth in ten a background range on a foreground
    // corner or the reverse).
    EXPECT_LT(r.median_rel, 0.005) << rig.cameras[c].name;
    EXPECT_LT(r.p90_rel, 0.05) << rig.cameras[c].name;
  }
  const double fraction = double(with_depth) / features;
  std::cout << "nuscenes all: " << features << " features, " << 100 * fraction << " % with depth\n";
  // A 32-beam LiDAR covers the lower part of the images, never the sky;
  // FAST corners cluster on trees and silhouettes (often rejected).
  // Measured: 25.5 % (25.7 % before; the edge test rejects about 1 in 25).
  EXPECT_GT(fraction, 0.22);
  EXPECT_LT(fraction, 0.9);
}

TEST(DepthRealData, LidarCameraPairRadtanLeaveOneOut) {
  OMNISLAM_NEEDS_TEST_DATA();
  const std::string dir = kData + "/lidar_camera_pair/";
  std::ifstream inf(dir + "center_camera-intrinsic.json");
  std::ifstream exf(dir + "top_center_lidar-to-center_camera-extrinsic.json");
  ASSERT_TRUE(inf.good() && exf.good());
  const auto intr = nlohmann::json::parse(inf)["center_camera-intrinsic"]["param"];
  const auto extr = nlohmann::json::parse(exf)["top_center_lidar-to-center_camera-extrinsic"]["param"];
  const cv::Mat gray = cv::imread(dir + "0.png", cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(gray.empty());
  // The intrinsic file's image height (1080) contradicts the image (1200
  // rows); the image is the truth (../shared/data/README.md). Report it.
  const int file_w = intr["img_dist_w"].get<int>(), file_h = intr["img_dist_h"].get<int>();
  EXPECT_EQ(gray.cols, file_w);
  EXPECT_EQ(gray.rows, 1200);
  if (file_h != gray.rows)
    std::cout << "lidar_camera_pair: center_camera-intrinsic.json says img_dist_h " << file_h << ", the image has "
              << gray.rows << " rows; using the image size\n";
  const auto& K = intr["cam_K"]["data"];
  const auto& D = intr["cam_dist"]["data"][0];
  auto model = make_camera_model("pinhole-radtan",
                                 {K[0][0].get<double>(), K[1][1].get<double>(), K[0][2].get<double>(), K[1][2].get<double>(),
                                  D[0].get<double>(), D[1].get<double>(), D[2].get<double>(), D[3].get<double>()});
  ASSERT_TRUE(model.ok()) << model.message();
  Rig rig;
  rig.lidar = RigLidar{"top_center_lidar", Eigen::Isometry3d::Identity()};
  RigCamera rc;
  rc.name = "center_camera";
  rc.camera = Camera(*model, gray.cols, gray.rows);
  rc.T_rig_cam = isometry(matrix4(extr["sensor_calib"]["data"])).inverse();
  rig.cameras.push_back(rc);
  // ASCII PCD: x y z intensity.
  std::ifstream pf(dir + "0.pcd");
  ASSERT_TRUE(pf.good());
  std::string line;
  while (std::getline(pf, line) && line.rfind("DATA", 0) != 0) {
  }
  ASSERT_EQ(line, "DATA ascii");
  std::vector<Eigen::Vector3f> p_lidar;
  float x, y, z, intensity;
  while (pf >> x >> y >> z >> intensity) p_lidar.emplace_back(x, y, z);
  ASSERT_EQ(p_lidar.size(), 78238u);
  const auto bearings = fast_bearings(gray, rig.cameras[0].camera);
  ASSERT_GT(bearings.size(), 300u);
  // No ring field: the neighbourhood radius is the configured one. Most
  // returns here are 20-80 m away: the plane residual limit is set for that
  // sensor's noise at range (5 cm or 0.5 % of the range).
  DepthConfig config;
  config.max_plane_rms_m = 0.05;
  config.max_plane_rms_rel = 0.005;
  const LooResult r = leave_one_out(rig, 0, p_lidar, {}, bearings, config);
  std::cout << "lidar_camera_pair: " << r.features << " FAST features, " << r.with_depth << " with depth ("
            << 100 * r.fraction() << " %), " << r.compared << " compared, median rel error " << 100 * r.median_rel
            << " %, p90 " << 100 * r.p90_rel << " % [" << r.statuses << "]\n";
  ASSERT_GT(r.compared, 10u);
  // Measured: median 0.16 %, p90 0.94 % (before: 0.61 %, 59 %).
  EXPECT_LT(r.median_rel, 0.005);
  EXPECT_LT(r.p90_rel, 0.02);
  EXPECT_GT(r.fraction(), 0.05);
  EXPECT_LT(r.fraction(), 0.9);
}

}  // namespace
}  // namespace omnislam::depth
