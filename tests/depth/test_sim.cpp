// Ground truth from the rig simulator ([C]): the ladybug5 preset with its
// 32-beam LiDAR driving a loop through a procedural town. Scans are skewed by
// the motion (each point from the pose at its firing time) and de-skewed with
// the trajectory's poses; FAST corners (OpenCV) of the rendered images get
// depth, and the simulator's range map at the feature pixel is the truth.
// OMNISLAM_DEPTH_SIM_FULL builds the full-resolution variant (label `long`).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>

#include <opencv2/features2d.hpp>

#include "fusion/depth/depth_registrar.hpp"
#include "fusion/sim/lidar.hpp"
#include "fusion/sim/presets.hpp"
#include "fusion/sim/render.hpp"
#include "fusion/sim/trajectory.hpp"
#include "fusion/sim/world.hpp"
#include "tests/support/sim_depth_scan.hpp"

#ifndef OMNISLAM_DEPTH_SIM_FULL
#define OMNISLAM_DEPTH_SIM_FULL 0
#endif

namespace omnislam::depth {
namespace {

constexpr double kScale = OMNISLAM_DEPTH_SIM_FULL ? 1.0 : 0.25;
constexpr int kFrames = OMNISLAM_DEPTH_SIM_FULL ? 10 : 3;
constexpr int kMaxFeatures = 600;

struct Stats {
  std::size_t status[kNumDepthStatus] = {};
  std::size_t in_lidar_fov = 0, in_lidar_fov_with_depth = 0;
  std::size_t in_fov_status[kNumDepthStatus] = {};
  std::vector<double> rel;  ///< |range - truth| / truth of features with depth and a surface
  std::vector<double> z;    ///< |range - truth| / sigma of the same features
  std::size_t features = 0, with_depth = 0, surface = 0, surface_with_depth = 0;
  std::size_t sky = 0, sky_no_return = 0, sky_with_depth = 0;
  std::size_t edges = 0, edges_foreground = 0, edges_right = 0;
};

Stats run() {
  Stats st;
  auto preset = sim::make_preset("ladybug5", kScale);
  EXPECT_TRUE(preset.ok()) << preset.message();
  auto traj = sim::Trajectory::make_loop(300.0, 7.0);
  EXPECT_TRUE(traj.ok()) << traj.message();
  sim::WorldOptions wo;
  wo.seed = 11;
  wo.road_xy = traj->path_xy(1.0);
  auto world = sim::World::generate(wo);
  EXPECT_TRUE(world.ok()) << world.message();
  const Rig& rig = preset->rig;
  auto reg = DepthRegistrar::create(DepthConfig{}, rig);
  EXPECT_TRUE(reg.ok()) << reg.message();
  std::vector<sim::CameraRays> rays;
  for (const auto& c : rig.cameras) rays.emplace_back(c.camera, 1);
  for (int f = 0; f < kFrames; ++f) {
    const TimeNs t_scan = traj->start_ns() + f * 2'000'000'000LL;
    const TimeNs t_exposure = t_scan + 50'000'000;
    // The pose source: the trajectory (as the optimiser's RigPose would be).
    for (TimeNs t = t_scan - 100'000'000; t <= t_scan + 200'000'000; t += 10'000'000)
      EXPECT_TRUE((*reg)->add_pose(t, traj->T_world_rig(t)).ok());
    const sim::LidarScan scan = sim::simulate_scan(*world, preset->lidar, *traj, rig.lidar->T_rig_lidar, t_scan, 100 + f);
    EXPECT_TRUE((*reg)->add_scan(test::to_depth_scan(scan, f)).ok());
    for (std::size_t c = 0; c < rig.cameras.size(); ++c) {
      const Eigen::Isometry3d T_world_cam = traj->T_world_rig(t_exposure) * rig.cameras[c].T_rig_cam;
      sim::RenderOptions ro;
      ro.threads = 1;
      ro.camera_index = static_cast<int>(c);
      ro.frame_index = f;
      sim::FloatImage range;
      const sim::GrayImage img = sim::render(*world, rays[c], T_world_cam, ro, &range);
      const cv::Mat gray(img.height, img.width, CV_8UC1, const_cast<std::uint8_t*>(img.pixels.data()));
      std::vector<cv::KeyPoint> kps;
      cv::FAST(gray, kps, 15, true);
      std::sort(kps.begin(), kps.end(), [](const auto& a, const auto& b) { return a.response > b.response; });
      std::vector<Eigen::Vector3f> bearings;
      std::vector<Eigen::Vector2i> px;
      for (const auto& k : kps) {
        const int u = static_cast<int>(std::lround(k.pt.x)), v = static_cast<int>(std::lround(k.pt.y));
        if (!rays[c].valid(u, v)) continue;
        bearings.push_back(rays[c].bearing_cam(u, v).cast<float>());
        px.emplace_back(u, v);
        if (static_cast<int>(bearings.size()) >= kMaxFeatures) break;
      }
      // FAST finds few corners in the smooth sky: probe it on a pixel grid
      // too, where the sky fills the largest neighbourhood around the pixel.
      const std::size_t num_fast = bearings.size();
      for (int v = 0; v < img.height; v += 8)
        for (int u = 0; u < img.width; u += 8) {
          if (!rays[c].valid(u, v)) continue;
          const int w = static_cast<int>(std::ceil((*reg)->config().max_angular_radius_rad / rays[c].pixel_angle(u, v))) + 1;
          bool sky = u >= w && v >= w && u + w < img.width && v + w < img.height;
          for (int dv = -w; dv <= w && sky; ++dv)
            for (int du = -w; du <= w && sky; ++du) sky = std::isnan(range.at(u + du, v + dv)) && rays[c].valid(u + du, v + dv);
          if (!sky) continue;
          bearings.push_back(rays[c].bearing_cam(u, v).cast<float>());
          px.emplace_back(u, v);
        }
      auto res = (*reg)->register_features(static_cast<int>(c), t_exposure, bearings);
      EXPECT_TRUE(res.ok()) << res.message();
      for (std::size_t i = 0; i < bearings.size(); ++i) {
        const FeatureDepth& d = res->depths[i];
        if (i >= num_fast) {
          ++st.sky;
          st.sky_no_return += d.status == DepthStatus::kNoReturn;
          st.sky_with_depth += d.status == DepthStatus::kOk;
          continue;
        }
        const int u = px[i].x(), v = px[i].y();
        const float truth = range.at(u, v);
        // Foreground / background around the pixel (3 px), for edges.
        float lo = INFINITY, hi = 0;
        bool any_sky = false;
        for (int dv = -3; dv <= 3; ++dv)
          for (int du = -3; du <= 3; ++du) {
            const int uu = std::clamp(u + du, 0, img.width - 1), vv = std::clamp(v + dv, 0, img.height - 1);
            const float r = range.at(uu, vv);
            if (std::isnan(r)) {
              any_sky = true;
              continue;
            }
            lo = std::min(lo, r);
            hi = std::max(hi, r);
          }
        ++st.features;
        ++st.status[static_cast<int>(d.status)];
        const bool ok = d.status == DepthStatus::kOk;
        st.with_depth += ok;
        if (std::isnan(truth)) continue;
        ++st.surface;
        st.surface_with_depth += ok;
        {
          // Inside the LiDAR's vertical field of view (seen from the LiDAR, 1 deg margin)?
          const Eigen::Vector3d p_rig = rig.cameras[c].T_rig_cam * (truth * bearings[i].cast<double>());
          const Eigen::Vector3d p_l = rig.lidar->T_rig_lidar.inverse() * p_rig;
          const double el = std::atan2(p_l.z(), p_l.head<2>().norm()) * 180 / M_PI;
          if (el > preset->lidar.min_elevation_deg + 1 && el < preset->lidar.max_elevation_deg - 1 && truth < preset->lidar.max_range_m) {
            ++st.in_lidar_fov;
            st.in_lidar_fov_with_depth += ok;
            ++st.in_fov_status[static_cast<int>(d.status)];
          }
        }
        if (!ok) continue;
        if (!any_sky && hi > 1.2 * lo) {  // a depth discontinuity at the feature
          ++st.edges;
          st.edges_foreground += std::abs(d.range_m - lo) < std::abs(d.range_m - hi);
          st.edges_right += std::abs(d.range_m - truth) < 0.05 * truth;
        }
        st.rel.push_back(std::abs(d.range_m - truth) / truth);
        st.z.push_back(std::abs(d.range_m - truth) / d.sigma_m);
      }
    }
  }
  return st;
}

TEST(DepthSim, Ladybug5With32BeamLidarMatchesGroundTruth) {
  Stats st = run();
  ASSERT_GT(st.rel.size(), 100u);
  std::sort(st.rel.begin(), st.rel.end());
  const double median = st.rel[st.rel.size() / 2];
  const double p90 = st.rel[st.rel.size() * 9 / 10];
  const double fraction = double(st.with_depth) / st.features;
  const double surface_fraction = double(st.surface_with_depth) / st.surface;
  const double lidar_fraction = double(st.in_lidar_fov_with_depth) / st.in_lidar_fov;
  std::cout << "ladybug5 x" << kScale << ", " << kFrames << " frames: " << st.features << " FAST features, "
            << 100 * fraction << " % with depth (" << 100 * surface_fraction << " % of those on a surface); median rel error "
            << 100 * median << " %, p90 " << 100 * p90 << " %; sky " << st.sky << " (" << st.sky_no_return
            << " NO_RETURN, " << st.sky_with_depth << " with depth); edges " << st.edges << " (" << st.edges_foreground
            << " foreground, " << st.edges_right << " within 5 % of the truth at the pixel)\n";
  for (int k = 0; k < kNumDepthStatus; ++k) std::cout << to_string(static_cast<DepthStatus>(k)) << "=" << st.status[k] << "/" << st.in_fov_status[k] << " ";
  std::cout << "(all/in the LiDAR's field of view)\nin the LiDAR's field of view: " << st.in_lidar_fov << " features, "
            << 100 * lidar_fraction << " % with depth\n";
  const auto within = [&](double k) {
    return double(std::count_if(st.z.begin(), st.z.end(), [&](double z) { return z <= k; })) / st.z.size();
  };
  std::cout << "sigma_m: |error| <= 1 sigma " << 100 * within(1) << " %, <= 2 sigma " << 100 * within(2)
            << " %, <= 3 sigma " << 100 * within(3) << " % (a Gaussian: 68.3 / 95.4 / 99.7 %)\n";
  // Measured (2026-12-18): 91 / 95.2 / 97.5 % (without the edge term of
  // sigma_m: 86 / 88.6 / 89.4 %, the tail all features within a LiDAR point
  // of a silhouette).
  EXPECT_GE(within(2), 0.90);
  EXPECT_LE(within(2), 0.98);
  EXPECT_GE(within(3), 0.95);
  EXPECT_LE(median, 0.01);
  // Half of the ladybug5's view is above the 32-beam LiDAR's +15 deg (and
  // the up camera sees no LiDAR at all): the 60 % is of the features the
  // LiDAR can see (their surface point within its elevation range).
  EXPECT_GE(lidar_fraction, 0.6);
  ASSERT_GT(st.sky, 100u);
  EXPECT_EQ(st.sky_with_depth, 0u);
  EXPECT_EQ(st.sky_no_return, st.sky);
  // Features with a depth discontinuity within 3 px: the ray takes the
  // surface of the LiDAR point nearest to it, so its depth is the truth at
  // the pixel or (within a LiDAR point of the silhouette) the other
  // surface's. Measured (2026-12-18): x0.25 121 of 229 within 5 % of the
  // truth, 114 the nearer surface's (before: the nearer surface always, 173
  // of 177); full size 236 of 680, 446 the nearer (3 px is 4x nearer the
  // silhouette there).
  if (st.edges >= 10) {
    EXPECT_GE(st.edges_right, (OMNISLAM_DEPTH_SIM_FULL ? 0.25 : 0.4) * st.edges);
  }
}

}  // namespace
}  // namespace omnislam::depth
