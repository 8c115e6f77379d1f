// ExtrinsicsRefiner (extrinsics_refinement.hpp) against a closed-form truth:
// a five-camera ring plus an upward camera drives a circle among points;
// the calibration's camera rotations are off by ~0.15 deg; every point is
// made, as the odometry makes a LiDAR point, along the *calibrated* ray of
// the camera that first sees it at its true range; later frames observe the
// true bearings. The refiner must recover each camera's true rotation up to
// the common rotation (the gauge), leave the camera that sees nothing alone,
// and do nothing when disabled. The whole-pipeline check is
// SimPipeline.RefinedCameraRotationsApproachTheTruth.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "fusion/estimation/extrinsics_refinement.hpp"
#include "fusion/estimation/odometry_config.hpp"
#include "fusion/estimation/se3.hpp"

namespace omnislam::estimation {
namespace {

constexpr double kDeg = M_PI / 180.0;

// Camera frame: z forward, x right, y down. Ring cameras look out at yaw
// 72 k deg, 6 cm from the rig centre; camera 5 looks up.
RigExtrinsics ring_rig() {
  RigExtrinsics T;
  for (int k = 0; k < 5; ++k) {
    const double psi = 72.0 * k * kDeg;
    Eigen::Matrix3d R;
    R.col(0) = Eigen::Vector3d(std::sin(psi), -std::cos(psi), 0.0);
    R.col(1) = Eigen::Vector3d(0.0, 0.0, -1.0);
    R.col(2) = Eigen::Vector3d(std::cos(psi), std::sin(psi), 0.0);
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    t.linear() = R;
    t.translation() = 0.06 * R.col(2);
    T.push_back(t);
  }
  Eigen::Isometry3d up = Eigen::Isometry3d::Identity();
  up.linear().col(0) = Eigen::Vector3d::UnitX();
  up.linear().col(1) = Eigen::Vector3d::UnitY();
  up.linear().col(2) = Eigen::Vector3d::UnitZ();
  up.translation() = Eigen::Vector3d(0.0, 0.0, 0.08);
  T.push_back(up);
  return T;
}

struct Scenario {
  RigExtrinsics truth, file;
  std::vector<Eigen::Vector3d> eps_true;  // truth = Exp(eps) file
};

// The ring cameras' errors have zero mean: a common rotation of the cameras
// is the rig's own (the refiner's gauge holds it), which the poses given here
// (the truth) do not absorb as an estimated trajectory would.
Scenario perturbed(std::uint64_t seed) {
  Scenario s;
  s.truth = ring_rig();
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0.0, 0.15 * kDeg / std::sqrt(3.0));
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (std::size_t c = 0; c < s.truth.size(); ++c) {
    s.eps_true.emplace_back(n(rng), n(rng), n(rng));
    if (c < 5) mean += s.eps_true.back() / 5.0;
  }
  for (std::size_t c = 0; c < 5; ++c) s.eps_true[c] -= mean;
  for (std::size_t c = 0; c < s.truth.size(); ++c) {
    Eigen::Isometry3d f = s.truth[c];
    f.linear() = so3_exp(-s.eps_true[c]) * s.truth[c].linear();
    s.file.push_back(f);
  }
  return s;
}

// The rig on a circle of radius 30 m, 1 m per frame, heading along it.
Eigen::Isometry3d rig_pose(int k) {
  const double a = k / 30.0;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(30.0 * std::sin(a), 30.0 * (1.0 - std::cos(a)), 0.0);
  T.linear() = Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return T;
}

struct Feed {
  ExtrinsicsRefiner refiner;
  std::size_t observations = 0, cross = 0;
};

// Feeds `frames` frames; bearing noise sigma_rad (seeded).
Feed feed(const Scenario& s, const ExtrinsicsRefinementOptions& options, std::uint64_t seed, int frames,
         double noise_rad) {
  Feed run{ExtrinsicsRefiner(s.file, options, 1e-3)};
  std::mt19937_64 rng(seed + 1000);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> n(0.0, noise_rad);
  // Points beside the circle, 4-25 m off it, -1.5..3 m high.
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 1500; ++i) {
    const double a = u(rng) * (frames + 20) / 30.0;
    const double r = 30.0 + (u(rng) < 0.5 ? -1.0 : 1.0) * (4.0 + 21.0 * u(rng));
    points.emplace_back(r * std::sin(a), 30.0 - r * std::cos(a), -1.5 + 4.5 * u(rng));
  }
  struct Origin {
    bool made = false;
    RefinementObservation o;
  };
  std::vector<Origin> origin(points.size());
  for (int k = 0; k < frames; ++k) {
    const Eigen::Isometry3d T = rig_pose(k);
    std::vector<RefinementObservation> obs;
    for (std::size_t i = 0; i < points.size(); ++i) {
      for (std::uint32_t c = 0; c < s.truth.size(); ++c) {
        const Eigen::Isometry3d T_world_cam = T * s.truth[c];
        const Eigen::Vector3d p_cam = T_world_cam.inverse() * points[i];
        const double range = p_cam.norm();
        if (range > 40.0 || p_cam.z() < std::cos(50.0 * kDeg) * range) continue;  // a 100 deg cone
        Eigen::Vector3d b = p_cam / range;
        b = (b + tangent_basis(b) * Eigen::Vector2d(n(rng), n(rng))).normalized();
        if (!origin[i].made) {
          // Made as the odometry makes a LiDAR point: the true range along
          // the calibrated ray, from the calibrated camera centre.
          const Eigen::Isometry3d T_world_cam_file = T * s.file[c];
          PointOrigin& o = origin[i].o.origin;
          o.camera = c;
          o.c_world = T_world_cam_file.translation();
          o.p_world = T_world_cam_file * Eigen::Vector3d(range * b);
          o.R_world_rig = T.linear();
          o.range_sigma_m = 0.05;
          origin[i].made = true;
          break;  // one camera per point per frame
        }
        RefinementObservation o = origin[i].o;
        o.camera_index = c;
        o.bearing_cam = b;
        obs.push_back(o);
        run.cross += c != o.origin.camera;
        break;
      }
    }
    run.observations += obs.size();
    run.refiner.add_frame(obs, T);
  }
  return run;
}

// Per camera |eps_est - (eps_true - mean over the refined cameras)| [rad].
std::vector<double> errors(const Scenario& s, const ExtrinsicsRefiner& r, const std::vector<std::size_t>& cams) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (std::size_t c : cams) mean += s.eps_true[c] / static_cast<double>(cams.size());
  std::vector<double> e;
  for (std::size_t c : cams) e.push_back((r.correction(c) - (s.eps_true[c] - mean)).norm());
  return e;
}

TEST(ExtrinsicsRefiner, RecoversEachCameraRotationUpToTheCommonOne) {
  // Measured (seeds 1 / 2 / 3, 0.21-0.22 deg before): noise-free max error
  // 0.00015 / 0.00017 / 0.00068 deg (the linearisation); with 1 mrad bearing
  // noise (also on the ray each point is made along) 0.014 / 0.015 / 0.027 deg.
  for (const std::uint64_t seed : {1u, 2u, 3u}) {
    for (const double noise : {0.0, 1e-3}) {
      const Scenario s = perturbed(seed);
      ExtrinsicsRefinementOptions options;
      options.enabled = true;
      Feed run = feed(s, options, seed, 90, noise);
      ASSERT_TRUE(run.refiner.update()) << run.refiner.note();
      std::vector<std::size_t> cams;
      for (std::size_t c = 0; c < 5; ++c) {
        EXPECT_TRUE(run.refiner.applied(c)) << "seed " << seed << " camera " << c;
        cams.push_back(c);
      }
      // The upward camera sees none of the points: not observable, not corrected.
      EXPECT_FALSE(run.refiner.applied(5)) << "seed " << seed;
      EXPECT_EQ(run.refiner.correction(5), Eigen::Vector3d::Zero());
      EXPECT_TRUE(run.refiner.T_rig_cam()[5].isApprox(s.file[5]));
      const std::vector<double> e = errors(s, run.refiner, cams);
      double before = 0, worst = 0;
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      for (std::size_t c : cams) mean += s.eps_true[c] / 5.0;
      for (std::size_t c : cams) before = std::max(before, (s.eps_true[c] - mean).norm());
      for (double x : e) worst = std::max(worst, x);
      std::printf("seed %llu, noise %.0e rad: %zu observations (%zu by another camera); max error %.5f deg "
                  "(%.3f deg before)\n",
                  static_cast<unsigned long long>(seed), noise, run.observations, run.cross, worst / kDeg,
                  before / kDeg);
      EXPECT_GT(run.cross, run.observations / 20) << "the scenario must re-observe points across cameras";
      EXPECT_LE(worst, (noise == 0.0 ? 0.0015 : 0.05) * kDeg) << "seed " << seed << " noise " << noise;
      // The applied extrinsics are Exp(eps) R_file with the file's translations.
      for (std::size_t c : cams) {
        EXPECT_TRUE(run.refiner.T_rig_cam()[c].linear().isApprox(so3_exp(run.refiner.correction(c)) *
                                                                 s.file[c].linear()));
        EXPECT_EQ(run.refiner.T_rig_cam()[c].translation(), s.file[c].translation());
      }
    }
  }
}

TEST(ExtrinsicsRefiner, WaitsForItsFramesAndDoesNothingWhenDisabled) {
  const Scenario s = perturbed(4);
  ExtrinsicsRefinementOptions options;
  options.enabled = true;
  options.min_frames = 200;
  Feed early = feed(s, options, 4, 90, 1e-3);
  EXPECT_FALSE(early.refiner.update());
  EXPECT_NE(early.refiner.note().find("200"), std::string::npos) << early.refiner.note();
  options = {};
  Feed off = feed(s, options, 4, 90, 1e-3);
  EXPECT_FALSE(off.refiner.enabled());
  EXPECT_FALSE(off.refiner.update());
  EXPECT_EQ(off.refiner.frames(), 0);
  for (std::size_t c = 0; c < s.file.size(); ++c) EXPECT_TRUE(off.refiner.T_rig_cam()[c].isApprox(s.file[c]));
  // A correction beyond max_correction_rad is refused (the file far off).
  options.enabled = true;
  options.max_correction_rad = 0.5 * 0.15 * kDeg;
  Feed capped = feed(s, options, 4, 90, 0.0);
  EXPECT_FALSE(capped.refiner.update());
  EXPECT_NE(capped.refiner.note().find("max_correction_rad"), std::string::npos) << capped.refiner.note();
}

TEST(ExtrinsicsRefiner, OptionsAreValidatedAndReadFromYaml) {
  ExtrinsicsRefinementOptions o;
  EXPECT_TRUE(o.validate());
  o.prior_sigma_rad = 0.0;
  EXPECT_NE(o.validate().message().find("extrinsics_refinement.prior_sigma_rad"), std::string::npos);
  o = {};
  o.min_frames = 0;
  EXPECT_NE(o.validate().message().find("extrinsics_refinement.min_frames"), std::string::npos);
  const YAML::Node y = YAML::Load(
      "optimiser:\n  extrinsics_refinement:\n    enabled: true\n    prior_sigma_rad: 0.002\n    min_frames: 12\n");
  auto opt = odometry_options_from_yaml(y);
  ASSERT_TRUE(opt) << opt.message();
  EXPECT_TRUE(opt->extrinsics_refinement.enabled);
  EXPECT_EQ(opt->extrinsics_refinement.prior_sigma_rad, 0.002);
  EXPECT_EQ(opt->extrinsics_refinement.min_frames, 12);
  const YAML::Node bad = YAML::Load("optimiser:\n  extrinsics_refinement:\n    huber_sigmas: -1\n");
  auto e = odometry_options_from_yaml(bad);
  ASSERT_FALSE(e);
  EXPECT_NE(e.message().find("huber_sigmas"), std::string::npos) << e.message();
}

}  // namespace
}  // namespace omnislam::estimation
