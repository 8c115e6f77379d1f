// Depth room parts: config validation, the angular indices against brute
// force, pose interpolation against closed-form motion, de-skew of a moving
// sensor, time association and bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <random>
#include <set>

#include "common/camera/camera_model.hpp"
#include "fusion/depth/angular_index.hpp"
#include "fusion/depth/depth_registrar.hpp"
#include "fusion/depth/pose_history.hpp"
#include "tests/depth/depth_test_util.hpp"
#include "tests/depth/synthetic_scene.hpp"

namespace omnislam::depth {
namespace {

constexpr TimeNs kStamp = 1'700'000'000'000'000'000;

Camera pinhole(int w = 640, int h = 480, double f = 400) {
  auto m = make_camera_model("pinhole-radtan", {f, f, (w - 1) / 2.0, (h - 1) / 2.0, 0, 0, 0, 0});
  EXPECT_TRUE(m.ok()) << m.message();
  return Camera(*m, w, h);
}

// ---------------------------------------------------------------- config
TEST(DepthConfig, DefaultsAreValid) { EXPECT_TRUE(DepthConfig{}.validate().ok()); }

TEST(DepthConfig, BadValuesNameTheKey) {
  auto expect_key = [](DepthConfig c, const std::string& key) {
    auto s = c.validate();
    ASSERT_FALSE(s.ok()) << key;
    EXPECT_NE(s.message().find("depth." + key + ":"), std::string::npos) << s.message();
  };
  DepthConfig c;
  c.min_support = 2;
  expect_key(c, "min_support");
  c = {};
  c.angular_radius_rad = NAN;
  expect_key(c, "angular_radius_rad");
  c = {};
  c.max_incidence_rad = 2.0;
  expect_key(c, "max_incidence_rad");
  c = {};
  c.max_range_m = 0.1;
  expect_key(c, "max_range_m");
  c = {};
  c.max_scan_age_ns = 0;
  expect_key(c, "max_scan_age_ns");
  c = {};
  c.max_angular_radius_rad = 0.001;
  expect_key(c, "max_angular_radius_rad");
  c = {};
  c.widen_factor = 0.5;
  expect_key(c, "widen_factor");
  c = {};
  c.edge_cone_fraction = 1.5;
  expect_key(c, "edge_cone_fraction");
  c.edge_cone_fraction = -0.1;
  expect_key(c, "edge_cone_fraction");
  c = {};
  c.edge_sigma_factor = NAN;
  expect_key(c, "edge_sigma_factor");
}

TEST(DepthConfig, YamlSection) {
  auto c = parse_depth_config(
      "depth:\n  min_support: 7\n  index: kdtree\n  max_range_m: 80\n  edge_cone_fraction: 0.3\n  edge_parallax: false\n",
      "t.yaml");
  ASSERT_TRUE(c.ok()) << c.message();
  EXPECT_EQ(c->edge_cone_fraction, 0.3);
  EXPECT_FALSE(c->edge_parallax);
  EXPECT_EQ(c->min_support, 7);
  EXPECT_EQ(c->index, IndexKind::kKdTree);
  EXPECT_EQ(c->max_range_m, 80);
  auto none = parse_depth_config("transport:\n  domain_id: 3\n", "t.yaml");
  ASSERT_TRUE(none.ok());
  EXPECT_EQ(none->min_support, DepthConfig{}.min_support);
  auto unknown = parse_depth_config("depth:\n  min_suport: 7\n", "t.yaml");
  ASSERT_FALSE(unknown.ok());
  EXPECT_NE(unknown.message().find("t.yaml: depth.min_suport: unknown key"), std::string::npos) << unknown.message();
  auto bad_index = parse_depth_config("depth:\n  index: octree\n", "t.yaml");
  ASSERT_FALSE(bad_index.ok());
  EXPECT_NE(bad_index.message().find("depth.index"), std::string::npos) << bad_index.message();
  auto invalid = parse_depth_config("depth:\n  min_support: 1\n", "t.yaml");
  ASSERT_FALSE(invalid.ok());
  EXPECT_NE(invalid.message().find("depth.min_support"), std::string::npos) << invalid.message();
}

// ---------------------------------------------------------------- index
TEST(AngularIndex, GridAndKdTreeEqualBruteForce) {
  std::mt19937 rng(7);
  std::normal_distribution<float> g;
  std::vector<Eigen::Vector3f> bearings;
  const float cos_max = std::cos(2.0f);  // 115 deg from the axis: a > 180 deg lens
  while (bearings.size() < 20000) {
    Eigen::Vector3f b(g(rng), g(rng), g(rng));
    b.normalize();
    if (b.z() >= cos_max) bearings.push_back(b);
  }
  auto grid = make_grid_index(bearings, 0.03, 2.0);
  auto kd = make_kdtree_index(bearings);
  for (int q = 0; q < 300; ++q) {
    Eigen::Vector3f query = bearings[(q * 7919) % bearings.size()];
    if (q % 3 == 0) query = Eigen::Vector3f(g(rng), g(rng), std::abs(g(rng)) - 0.3f).normalized();
    const double radius = 0.01 + 0.0002 * q;
    const float limit = static_cast<float>(4 * std::pow(std::sin(radius / 2), 2));
    std::set<std::uint32_t> brute;
    for (std::uint32_t i = 0; i < bearings.size(); ++i)
      if (std::acos(std::clamp(query.dot(bearings[i]), -1.0f, 1.0f)) < 2.0 &&
          (bearings[i] - query).squaredNorm() <= limit)
        brute.insert(i);
    std::vector<std::uint32_t> a, b;
    grid->query(query, radius, &a);
    kd->query(query, radius, &b);
    EXPECT_EQ(std::set<std::uint32_t>(a.begin(), a.end()), brute) << "query " << q;
    EXPECT_EQ(std::set<std::uint32_t>(b.begin(), b.end()), brute) << "query " << q;
  }
}

// ---------------------------------------------------------------- poses
/// Constant twist: v [m/s] along x, yaw rate w [rad/s], from the origin at kStamp.
Eigen::Isometry3d twist_pose(TimeNs t, double v = 8.0, double w = 1.0) {
  const double s = ns_to_s(t - kStamp);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(w * s, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(v * s, 0.5 * v * s, 0.1);
  return T;
}

TEST(PoseHistory, InterpolatesAndExtrapolatesConstantMotionExactly) {
  PoseHistory h(100'000'000);
  EXPECT_FALSE(h.at(kStamp));
  for (int k = 0; k <= 10; ++k) ASSERT_TRUE(h.add(kStamp + k * 20'000'000, twist_pose(kStamp + k * 20'000'000)).ok());
  for (TimeNs dt : {TimeNs(3'000'000), TimeNs(57'123'456), TimeNs(199'000'000), TimeNs(-40'000'000), TimeNs(290'000'000)}) {
    auto T = h.at(kStamp + dt);
    ASSERT_TRUE(T) << dt;
    EXPECT_TRUE(T->isApprox(twist_pose(kStamp + dt), 1e-9)) << dt << "\n" << T->matrix() << "\n" << twist_pose(kStamp + dt).matrix();
  }
  EXPECT_FALSE(h.at(kStamp + 200'000'000 + 100'000'001));
  EXPECT_FALSE(h.at(kStamp - 100'000'001));
  auto rel = h.relative(kStamp + 10'000'000, kStamp + 70'000'000);
  ASSERT_TRUE(rel);
  EXPECT_TRUE(rel->isApprox(twist_pose(kStamp + 10'000'000).inverse() * twist_pose(kStamp + 70'000'000), 1e-9));
  Eigen::Isometry3d bad = Eigen::Isometry3d::Identity();
  bad.linear() *= 2.0;
  EXPECT_FALSE(h.add(kStamp, bad).ok());
}

// ---------------------------------------------------------------- de-skew
struct DeskewResult {
  double median_rel = 0, p95_rel = 0;
  std::size_t ok = 0;
};

// Poses every 10 ms from 50 ms before the scan's stamp to poses_until after it
// (at most 250 ms); *compensated: the registrar de-skewed the scan.
DeskewResult deskew_run(bool with_poses, TimeNs exposure_offset, TimeNs poses_until = 250'000'000,
                        bool* compensated = nullptr) {
  testing::Scene scene = testing::box_room(12, 8, -6, 6);  // tall: mostly walls in view
  const Eigen::Isometry3d T_rig_cam = testing::looking(0.2, 0.0, {0.2, 0.0, 0.1});
  Eigen::Isometry3d T_rig_lidar = Eigen::Isometry3d::Identity();
  T_rig_lidar.translation() = Eigen::Vector3d(0.0, 0.1, 0.3);
  const Camera cam = pinhole();
  auto reg = DepthRegistrar::create(DepthConfig{}, testing::make_rig({{cam, T_rig_cam}}, T_rig_lidar));
  EXPECT_TRUE(reg.ok());
  testing::SpinningLidar l;
  l.el_min = -0.45;
  l.el_max = 0.45;
  const LidarScan scan = testing::simulate_scan(
      scene, l, [&](TimeNs t) { return twist_pose(t) * T_rig_lidar; }, kStamp);
  EXPECT_TRUE((*reg)->add_scan(scan).ok());
  if (with_poses) {
    for (TimeNs t = kStamp - 400'000'000; t <= kStamp + std::min<TimeNs>(poses_until, 250'000'000); t += 10'000'000)
      EXPECT_TRUE((*reg)->add_pose(t, twist_pose(t)).ok());
  }
  const TimeNs exposure = kStamp + exposure_offset;
  const auto grid = testing::feature_grid(cam, 16);
  auto res = (*reg)->register_features(0, exposure, grid.bearing_cam);
  EXPECT_TRUE(res.ok());
  if (compensated) *compensated = res.ok() && res->motion_compensated;
  const Eigen::Isometry3d T_world_cam = twist_pose(exposure) * T_rig_cam;
  std::vector<double> rel;
  for (std::size_t i = 0; i < grid.bearing_cam.size(); ++i) {
    const auto& d = res->depths[i];
    if (d.status != DepthStatus::kOk) continue;
    auto t = scene.raycast(T_world_cam.translation(), T_world_cam.linear() * grid.bearing_cam[i].cast<double>());
    EXPECT_TRUE(t);
    rel.push_back(std::abs(d.range_m - *t) / *t);
  }
  DeskewResult r;
  r.ok = rel.size();
  if (rel.empty()) return r;
  std::sort(rel.begin(), rel.end());
  r.median_rel = rel[rel.size() / 2];
  r.p95_rel = rel[rel.size() * 95 / 100];
  return r;
}

TEST(Deskew, MovingSensorWithKnownPosesMatchesClosedForm) {
  // 8 m/s and 1 rad/s: the sensor moves 0.8 m and turns 5.7 deg in a sweep.
  const DeskewResult with = deskew_run(true, 50'000'000);
  const DeskewResult without = deskew_run(false, 50'000'000);
  ASSERT_GT(with.ok, 200u);
  EXPECT_LT(with.median_rel, 0.002);
  EXPECT_LT(with.p95_rel, 0.01);
  // Without the poses the depths are visibly wrong: de-skew matters here.
  EXPECT_GT(without.median_rel, 5 * with.median_rel);
  EXPECT_GT(without.median_rel, 0.01) << "with " << with.median_rel << " (" << with.ok << " ok), without " << without.ok << " ok";
}

TEST(Deskew, ExposureAfterTheSweepUsesTheInterpolatedPose) {
  // Camera exposure 30 ms after the end of the sweep (still within max_scan_age_ns).
  const DeskewResult with = deskew_run(true, 130'000'000);
  ASSERT_GT(with.ok, 200u);
  EXPECT_LT(with.median_rel, 0.002);
  EXPECT_LT(with.p95_rel, 0.01);
}

TEST(Deskew, PosesAFrameOldAtSixHertzStillDeskewTheSweep) {
  // The pipeline at 6 Hz: when frame k's features reach the depth stage the
  // newest pose is frame k-1's, 167 ms before the exposure, and the scan
  // covering the exposure may end a sweep (here 100 ms) after it: 267 ms
  // beyond the newest pose. Extrapolated at constant velocity (exact for
  // this motion) the scan is de-skewed as with poses all around it.
  bool compensated = false, reference_compensated = false;
  const DeskewResult old_pose = deskew_run(true, 0, -166'666'667, &compensated);
  const DeskewResult all_poses = deskew_run(true, 0, 250'000'000, &reference_compensated);
  const DeskewResult without = deskew_run(false, 0);
  std::printf("poses a frame old: %zu ok, median %.5f, p95 %.5f; poses all around: %zu ok, median %.5f, p95 %.5f; "
              "no poses: median %.5f\n",
              old_pose.ok, old_pose.median_rel, old_pose.p95_rel, all_poses.ok, all_poses.median_rel,
              all_poses.p95_rel, without.median_rel);
  EXPECT_TRUE(compensated) << "DepthConfig::max_extrapolation_ns does not reach a sweep ending 267 ms after the newest pose";
  EXPECT_TRUE(reference_compensated);
  ASSERT_GT(old_pose.ok, 200u);
  EXPECT_NEAR(old_pose.median_rel, all_poses.median_rel, 1e-4);
  EXPECT_LT(old_pose.p95_rel, 2 * all_poses.p95_rel + 1e-4);
  EXPECT_GT(without.median_rel, 5 * old_pose.median_rel);
}

// ---------------------------------------------------------------- time association, bad input
class DepthInput : public ::testing::Test {
 protected:
  void SetUp() override {
    scene_.planes.push_back({Eigen::Vector3d::UnitX(), 6.0});
    rig_ = testing::make_rig({{pinhole(), testing::looking(0, 0)}});
    auto r = DepthRegistrar::create(DepthConfig{}, rig_);
    ASSERT_TRUE(r.ok()) << r.message();
    reg_ = std::move(*r);
    scan_ = testing::simulate_scan(scene_, testing::SpinningLidar{}, [](TimeNs) { return Eigen::Isometry3d::Identity(); },
                                   kStamp, 1);
    bearings_ = testing::feature_grid(rig_.cameras[0].camera, 40).bearing_cam;
  }
  testing::Scene scene_;
  Rig rig_;
  std::unique_ptr<DepthRegistrar> reg_;
  LidarScan scan_;
  std::vector<Eigen::Vector3f> bearings_;
};

TEST_F(DepthInput, BadPointsAreDroppedAndCounted) {
  ASSERT_TRUE(reg_->add_scan(scan_).ok());
  auto clean = reg_->register_features(0, kStamp, bearings_);
  ASSERT_TRUE(clean.ok());
  auto r2 = DepthRegistrar::create(DepthConfig{}, rig_);
  ASSERT_TRUE(r2.ok());
  LidarScan dirty = scan_;
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  for (const auto& p : {Eigen::Vector3f(nan, 0, 0), Eigen::Vector3f(1, inf, 0), Eigen::Vector3f(0, 0, 0),
                        Eigen::Vector3f(-inf, nan, 1)}) {
    dirty.p_lidar.push_back(p);
    dirty.time_offset_ns.push_back(0);
    dirty.ring.push_back(0);
  }
  auto rep = (*r2)->add_scan(dirty);
  ASSERT_TRUE(rep.ok()) << rep.message();
  EXPECT_EQ(rep->bad_points, 4u);
  auto res = (*r2)->register_features(0, kStamp, bearings_);
  ASSERT_TRUE(res.ok());
  ASSERT_EQ(res->depths.size(), clean->depths.size());
  int ok = 0;
  for (std::size_t i = 0; i < res->depths.size(); ++i) {
    EXPECT_EQ(res->depths[i].status, clean->depths[i].status);
    EXPECT_EQ(res->depths[i].range_m, clean->depths[i].range_m);
    EXPECT_TRUE(std::isfinite(res->depths[i].range_m) && std::isfinite(res->depths[i].sigma_m));
    ok += res->depths[i].status == DepthStatus::kOk;
  }
  EXPECT_GT(ok, 20);
}

TEST_F(DepthInput, EmptyOrAllBadScanIsAnErrorAndNotKept) {
  LidarScan empty;
  empty.stamp_ns = kStamp;
  auto r = reg_->add_scan(empty);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("no valid point"), std::string::npos) << r.message();
  LidarScan nan_scan = empty;
  nan_scan.p_lidar.assign(100, Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN()));
  EXPECT_FALSE(reg_->add_scan(nan_scan).ok());
  LidarScan wrong = scan_;
  wrong.time_offset_ns.pop_back();
  auto w = reg_->add_scan(wrong);
  ASSERT_FALSE(w.ok());
  EXPECT_NE(w.message().find("time offsets"), std::string::npos) << w.message();
  EXPECT_EQ(reg_->num_scans(), 0u);
  // Nothing kept: every feature is STALE_SCAN (no scan close enough), no depth.
  auto res = reg_->register_features(0, kStamp, bearings_);
  ASSERT_TRUE(res.ok());
  for (const auto& d : res->depths) {
    EXPECT_EQ(d.status, DepthStatus::kStaleScan);
    EXPECT_EQ(d.range_m, 0);
  }
}

TEST_F(DepthInput, StaleScanAndTimeAssociation) {
  ASSERT_TRUE(reg_->add_scan(scan_).ok());
  EXPECT_TRUE(reg_->has_scan_covering(kStamp + 50'000'000));
  EXPECT_FALSE(reg_->has_scan_covering(kStamp + 200'000'000));
  // 100 ms sweep + 100 ms age limit.
  auto stale = reg_->register_features(0, kStamp + 250'000'000, bearings_);
  ASSERT_TRUE(stale.ok());
  EXPECT_EQ(stale->scan_stamp_ns, kStamp);
  for (const auto& d : stale->depths) EXPECT_EQ(d.status, DepthStatus::kStaleScan);
  auto before = reg_->register_features(0, kStamp - 150'000'000, bearings_);
  for (const auto& d : before->depths) EXPECT_EQ(d.status, DepthStatus::kStaleScan);
  auto fresh = reg_->register_features(0, kStamp + 150'000'000, bearings_);
  int ok = 0;
  for (const auto& d : fresh->depths) ok += d.status == DepthStatus::kOk;
  EXPECT_GT(ok, 20);
  // A second, later scan: an exposure near it picks it.
  LidarScan next = scan_;
  next.stamp_ns = kStamp + 100'000'000;
  next.seq = 2;
  ASSERT_TRUE(reg_->add_scan(next).ok());
  EXPECT_EQ(reg_->register_features(0, kStamp + 210'000'000, bearings_)->scan_seq, 2u);
  EXPECT_EQ(reg_->register_features(0, kStamp + 40'000'000, bearings_)->scan_seq, 1u);
}

TEST_F(DepthInput, UnknownCameraAndInvalidBearings) {
  ASSERT_TRUE(reg_->add_scan(scan_).ok());
  auto unknown = reg_->register_features(3, kStamp, bearings_);
  ASSERT_FALSE(unknown.ok());
  EXPECT_NE(unknown.message().find("camera index 3"), std::string::npos) << unknown.message();
  EXPECT_FALSE(reg_->register_features(-1, kStamp, bearings_).ok());
  std::vector<Eigen::Vector3f> b = {Eigen::Vector3f(0, 0, 1), Eigen::Vector3f(NAN, 0, 1), Eigen::Vector3f(0, 0, 2),
                                    Eigen::Vector3f(0, 0, 0)};
  auto res = reg_->register_features(0, kStamp, b);
  ASSERT_TRUE(res.ok());
  EXPECT_EQ(res->depths[0].status, DepthStatus::kOk);
  EXPECT_NEAR(res->depths[0].range_m, 6.0, 0.01);
  for (int i = 1; i < 4; ++i) {
    EXPECT_EQ(res->depths[i].status, DepthStatus::kInvalidInput) << i;
    EXPECT_EQ(res->depths[i].range_m, 0);
  }
}

TEST(DepthRegistrar, RigWithoutLidarIsRejected) {
  Rig rig = testing::make_rig({{pinhole(), Eigen::Isometry3d::Identity()}});
  rig.lidar.reset();
  auto r = DepthRegistrar::create(DepthConfig{}, rig);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("no LiDAR"), std::string::npos);
  DepthConfig bad;
  bad.min_support = 0;
  EXPECT_FALSE(DepthRegistrar::create(bad, testing::make_rig({{pinhole(), Eigen::Isometry3d::Identity()}})).ok());
}

}  // namespace
}  // namespace omnislam::depth
