// One synthetic frame as messages: a rig (pinhole + 220 deg fisheye + LiDAR)
// in a room with a pole, its calibration, one scan and one FeatureSet per
// camera; and a recording NodeSink.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "common/camera/camera_model.hpp"
#include "common/msg/rig_calibration.hpp"
#include "common/msg/trace.hpp"
#include "services/depth_registration/depth_node.hpp"
#include "tests/depth/depth_test_util.hpp"
#include "tests/depth/synthetic_scene.hpp"

namespace omnislam::depth::testing {

inline constexpr TimeNs kFrameStamp = 1'700'000'000'000'000'000;

struct Frame {
  msg::RigCalibration calibration;
  msg::PointCloud scan;
  std::vector<msg::FeatureSet> feature_sets;  ///< one per camera
};

inline Frame make_frame() {
  Scene scene = box_room(9, 6, -1.5, 3);
  scene.cylinders.push_back({Eigen::Vector2d(4.0, 0.5), 0.2, -1.5, 3});
  auto pin = make_camera_model("pinhole-radtan", {400, 400, 319.5, 239.5, 0, 0, 0, 0});
  const double half = 110.0 * M_PI / 180.0;
  auto fish = make_camera_model("kannala-brandt", {380 / half, 380 / half, 399.5, 399.5, 0, 0, 0, 0});
  ValidArea area;
  area.max_angle_rad = half;
  area.circle_cx = area.circle_cy = 399.5;
  area.circle_radius = 380;
  Eigen::Isometry3d T_rig_lidar = Eigen::Isometry3d::Identity();
  T_rig_lidar.translation() = Eigen::Vector3d(0, 0, 0.25);
  const Rig rig = make_rig({{Camera(*pin, 640, 480), looking(0.0, 0.0, {0.1, 0, 0})},
                            {Camera(*fish, 800, 800, area), looking(M_PI, 0.1, {-0.1, 0, 0})}},
                           T_rig_lidar);
  Frame f;
  f.calibration = msg::to_msg(rig, "depth_test_rig", kFrameStamp);
  SpinningLidar l;
  l.rings = 32;
  l.el_min = -0.6;
  l.el_max = 0.4;
  const LidarScan scan = simulate_scan(scene, l, [&](TimeNs) { return T_rig_lidar; }, kFrameStamp, 7);
  f.scan.trace().exposure_ns(kFrameStamp);
  f.scan.trace().frame_seq(3);
  f.scan.sensor_name("lidar0");
  f.scan.scan_seq(scan.seq);
  f.scan.num_points(static_cast<std::uint32_t>(scan.p_lidar.size()));
  for (const auto& p : scan.p_lidar) {
    f.scan.xyz().push_back(p.x());
    f.scan.xyz().push_back(p.y());
    f.scan.xyz().push_back(p.z());
  }
  f.scan.ring().assign(scan.ring.begin(), scan.ring.end());
  f.scan.time_offset_ns().assign(scan.time_offset_ns.begin(), scan.time_offset_ns.end());
  for (std::size_t c = 0; c < rig.cameras.size(); ++c) {
    msg::FeatureSet fs;
    fs.trace().exposure_ns(kFrameStamp + 40'000'000);
    fs.trace().frame_seq(3);
    msg::add_stage(fs.trace(), "tracker" + std::to_string(c), kFrameStamp + 45'000'000);
    fs.camera_index(static_cast<std::uint32_t>(c));
    fs.image_width(rig.cameras[c].camera.width());
    fs.image_height(rig.cameras[c].camera.height());
    const FeatureGrid g = feature_grid(rig.cameras[c].camera, 24);
    for (std::size_t i = 0; i < g.bearing_cam.size(); ++i) {
      msg::Feature ft;
      ft.id((static_cast<std::uint64_t>(c) << 56) | i);
      ft.u(static_cast<float>(g.uv[i].x()));
      ft.v(static_cast<float>(g.uv[i].y()));
      ft.bearing_cam({g.bearing_cam[i].x(), g.bearing_cam[i].y(), g.bearing_cam[i].z()});
      fs.features().push_back(ft);
    }
    fs.quota(static_cast<std::uint32_t>(fs.features().size()));
    fs.num_candidates(fs.quota());
    f.feature_sets.push_back(fs);
  }
  return f;
}

struct RecordingSink {
  std::map<std::string, std::uint64_t> counters;
  std::map<std::string, std::uint64_t> gauges;
  std::vector<std::string> warnings, infos;
  NodeSink sink() {
    NodeSink s;
    s.count = [this](const std::string& c, std::uint64_t n) { counters[c] += n; };
    s.gauge = [this](const std::string& g, std::uint64_t v) { gauges[g] = v; };
    s.warn = [this](const std::string& m) { warnings.push_back(m); };
    s.info = [this](const std::string& m) { infos.push_back(m); };
    return s;
  }
};

}  // namespace omnislam::depth::testing
