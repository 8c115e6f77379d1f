// Real-sensor effects of the simulator: auto-exposure steps (the image
// really changes by the stated gain, steps are seeded and in range), a LiDAR
// at its own rate and phase with a clock offset (stamps vs true firing times,
// points unchanged by the clock), calibration error (the written rig.yaml
// differs from rig_true.yaml by exactly the stated angle / distance), the
// defaults leave a sequence unchanged, bad values name their key.
#include <cmath>
#include <filesystem>
#include <fstream>

#include <unistd.h>

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include "common/camera/rig_io.hpp"
#include "fusion/sim/dataset_writer.hpp"
#include "fusion/sim/sequence.hpp"

namespace omnislam::sim {
namespace {
namespace fs = std::filesystem;

SequenceOptions small(std::uint64_t seed) {
  SequenceOptions o;
  o.rig = *make_preset("stereo_pinhole", 0.25);
  o.rig.lidar.azimuth_steps = 256;
  o.duration_s = 3.0;
  o.camera_rate_hz = 6.0;
  o.lidar_rate_hz = 6.0;
  o.seed = seed;
  o.render.noise_sigma = 2.0;
  o.render.threads = 2;
  return o;
}

double angle_deg(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle() * 180.0 / M_PI;
}

TEST(ExposureSteps, GainChangesImageMeansByTheStatedFactor) {
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    SequenceOptions o = small(seed);
    const auto ref = Sequence::create(o);
    o.exposure_steps.mean_interval_s = 0.5;
    const auto seq = Sequence::create(o);
    ASSERT_TRUE(ref && seq) << seq.message();
    int steps_seen = 0;
    for (int cam = 0; cam < 2; ++cam) {
      const auto& steps = seq->exposure_steps(cam);
      ASSERT_GE(steps.size(), 2u) << "seed " << seed;  // ~6 expected in 3 s
      double prev = 1.0;
      for (const auto& s : steps) {
        EXPECT_GE(s.gain, 0.6);
        EXPECT_LE(s.gain, 1.4);
        EXPECT_GE(std::fabs(s.gain - prev), 0.1 - 1e-12);
        prev = s.gain;
      }
    }
    for (std::int64_t k = 0; k < seq->frame_count(); k += 3) {
      const Frame a = ref->frame(k), b = seq->frame(k);
      ASSERT_EQ(b.exposure_gain.size(), 2u);
      for (int cam = 0; cam < 2; ++cam) {
        const double g = b.exposure_gain[cam];
        EXPECT_EQ(g, exposure_gain_at(seq->exposure_steps(cam), b.stamp_ns));
        EXPECT_EQ(a.exposure_gain[cam], 1.0);
        // Ratio of sums over pixels that saturate in neither image.
        double sa = 0, sb = 0;
        for (std::size_t i = 0; i < a.images[cam].pixels.size(); ++i) {
          const int va = a.images[cam].pixels[i], vb = b.images[cam].pixels[i];
          if (va < 20 || va > 170 || vb >= 250) continue;
          sa += va;
          sb += vb;
        }
        ASSERT_GT(sa, 0);
        EXPECT_NEAR(sb / sa, g, 0.01) << "seed " << seed << " frame " << k << " camera " << cam;
        if (g == 1.0) {
          EXPECT_EQ(a.images[cam].pixels, b.images[cam].pixels);
        }
        steps_seen += g != 1.0;
      }
    }
    EXPECT_GT(steps_seen, 0) << "seed " << seed;
    // Seeded: the same options give the same steps, another seed others.
    const auto again = Sequence::create(o);
    EXPECT_EQ(again->exposure_steps(0).front().stamp_ns, seq->exposure_steps(0).front().stamp_ns);
    EXPECT_NE(seq->exposure_steps(0).front().stamp_ns, seq->exposure_steps(1).front().stamp_ns);
  }
}

TEST(ExposureSteps, MeanIntervalIsAsStated) {
  ExposureStepOptions e;
  e.mean_interval_s = 2.0;
  const TimeNs t0 = kDefaultStartNs, t1 = t0 + 2000'000'000'000LL;  // 2000 s
  const auto steps = make_exposure_steps(e, 7, 0, t0, t1);
  // ~1000 steps, Poisson: +-3 sigma ~ +-95.
  EXPECT_NEAR(static_cast<double>(steps.size()), 1000.0, 100.0);
  double lo = 2, hi = 0;
  for (const auto& s : steps) lo = std::min(lo, s.gain), hi = std::max(hi, s.gain);
  EXPECT_LT(lo, 0.62);
  EXPECT_GT(hi, 1.38);
}

TEST(Lidar, OwnRatePhaseAndClockOffset) {
  for (std::uint64_t seed : {1u, 4u}) {
    SequenceOptions o = small(seed);
    o.duration_s = 2.0;
    o.lidar_rate_hz = 10.0;  // cameras at 6 Hz
    o.lidar_offset_ns = 37'000'000;
    const auto same_clock = Sequence::create(o);
    o.lidar_clock_offset_ns = -30'000'000;
    const auto seq = Sequence::create(o);
    ASSERT_TRUE(seq && same_clock) << seq.message();
    EXPECT_EQ(seq->frame_count(), 12);
    EXPECT_EQ(seq->scan_count(), 20);
    const TimeNs t0 = seq->trajectory().start_ns();
    EXPECT_EQ(seq->frame_stamp_ns(5), t0 + 833'333'333);
    for (std::int64_t k : {0, 7, 19}) {
      EXPECT_EQ(seq->scan_true_start_ns(k), t0 + 37'000'000 + k * 100'000'000);
      EXPECT_EQ(seq->scan_stamp_ns(k), seq->scan_true_start_ns(k) - 30'000'000);
      const LidarScan s = seq->scan(k), r = same_clock->scan(k);
      EXPECT_EQ(s.stamp_ns, seq->scan_stamp_ns(k));
      EXPECT_EQ(r.stamp_ns, seq->scan_true_start_ns(k));
      EXPECT_EQ(seq->exact_scan(k).stamp_ns, s.stamp_ns);
      // The clock does not move the points: the same measurement, relabelled.
      ASSERT_EQ(s.size(), r.size());
      EXPECT_EQ(s.p_lidar, r.p_lidar);
      EXPECT_EQ(s.time_s, r.time_s);
      ASSERT_FALSE(s.time_s.empty());
      EXPECT_LT(s.time_s.back(), 0.1f);  // a 10 Hz sweep lasts 100 ms
      EXPECT_GT(s.time_s.back(), 0.09f);
    }
  }
}

class CalibrationFolder : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("omnislam_test_sim_calib_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(CalibrationFolder, WrittenExtrinsicsDifferFromTheTruthByTheStatedAmount) {
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    SequenceOptions o;
    o.rig = *make_preset("ladybug5", 0.05);
    o.rig.lidar.azimuth_steps = 64;
    o.rig.lidar.beams = 4;
    o.duration_s = 0.1;
    o.seed = seed;
    o.calibration_error = {0.15, 0.005, 0.15, 0.01};
    const auto seq = Sequence::create(o);
    ASSERT_TRUE(seq) << seq.message();
    fs::remove_all(dir_);
    ASSERT_TRUE(write_dataset(*seq, dir_.string()));
    const auto calib = read_rig_yaml((dir_ / "rig.yaml").string());
    const auto truth = read_rig_yaml((dir_ / "rig_true.yaml").string());
    ASSERT_TRUE(calib && truth) << calib.message() << truth.message();
    ASSERT_EQ(calib->cameras.size(), 6u);
    std::vector<Eigen::Vector3d> errors;
    for (std::size_t i = 0; i < 6; ++i) {
      const auto& Tc = calib->cameras[i].T_rig_cam;
      const auto& Tt = truth->cameras[i].T_rig_cam;
      EXPECT_TRUE(Tt.isApprox(o.rig.rig.cameras[i].T_rig_cam, 1e-12));
      EXPECT_NEAR(angle_deg(Tc, Tt), 0.15, 1e-6) << "camera " << i;
      EXPECT_NEAR((Tc.translation() - Tt.translation()).norm(), 0.005, 1e-9) << "camera " << i;
      errors.push_back(Tc.translation() - Tt.translation());
      EXPECT_EQ(calib->cameras[i].camera.model().params_vector(),
                truth->cameras[i].camera.model().params_vector());
    }
    EXPECT_GT((errors[0] - errors[1]).norm(), 1e-4);  // independent per camera
    ASSERT_TRUE(calib->lidar && truth->lidar);
    EXPECT_NEAR(angle_deg(calib->lidar->T_rig_lidar, truth->lidar->T_rig_lidar), 0.15, 1e-6);
    EXPECT_NEAR((calib->lidar->T_rig_lidar.translation() - truth->lidar->T_rig_lidar.translation()).norm(),
                0.01, 1e-9);
    // The sensor.yaml files are the calibration too.
    std::ifstream in(dir_ / "mav0" / "cam0" / "sensor.yaml");
    std::string text((std::istreambuf_iterator<char>(in)), {});
    const auto d = YAML::Load(text.substr(text.find('\n') + 1))["T_BS"]["data"].as<std::vector<double>>();
    EXPECT_NEAR(d[3], calib->cameras[0].T_rig_cam.translation().x(), 1e-12);
    EXPECT_GT(std::fabs(d[3] - truth->cameras[0].T_rig_cam.translation().x()) +
                  std::fabs(d[7] - truth->cameras[0].T_rig_cam.translation().y()) +
                  std::fabs(d[11] - truth->cameras[0].T_rig_cam.translation().z()),
              1e-4);
  }
}

TEST(SensorEffects, OffByDefaultAndTheSameBytes) {
  const SequenceOptions o = small(3);
  EXPECT_FALSE(o.exposure_steps.enabled());
  EXPECT_FALSE(o.calibration_error.enabled());
  const auto seq = Sequence::create(o);
  ASSERT_TRUE(seq);
  EXPECT_TRUE(seq->exposure_steps(0).empty());
  for (std::size_t i = 0; i < 2; ++i)
    EXPECT_TRUE(seq->calibration_rig().cameras[i].T_rig_cam.isApprox(o.rig.rig.cameras[i].T_rig_cam, 0.0));
  EXPECT_EQ(seq->scan_stamp_ns(3), seq->scan_true_start_ns(3));
  // An explicit exposure of 1 with the render path of an effect-free frame.
  RenderOptions ro = o.render;
  ro.seed = o.seed;
  ro.camera_index = 1;
  ro.frame_index = 4;
  const Frame f = seq->frame(4);
  EXPECT_EQ(f.images[1].pixels,
            render(seq->world(), seq->rays(1), f.T_world_cam[1], ro).pixels);
}

TEST(SensorEffects, InvalidValuesNameTheKey) {
  auto message = [](auto edit) {
    SequenceOptions o = small(1);
    edit(o);
    auto s = Sequence::create(o);
    return s ? std::string("ok") : s.message();
  };
  EXPECT_NE(message([](SequenceOptions& o) { o.exposure_steps.mean_interval_s = -1; })
                .find("exposure_steps.mean_interval_s"), std::string::npos);
  EXPECT_NE(message([](SequenceOptions& o) { o.exposure_steps.min_gain = 0; }).find("exposure_steps.min_gain"),
            std::string::npos);
  EXPECT_NE(message([](SequenceOptions& o) { o.exposure_steps.max_gain = 0.9; }).find("exposure_steps.max_gain"),
            std::string::npos);
  EXPECT_NE(message([](SequenceOptions& o) {
              o.exposure_steps.min_gain = 0.95;
              o.exposure_steps.max_gain = 1.05;
            }).find("exposure_steps.min_change"),
            std::string::npos);
  EXPECT_NE(message([](SequenceOptions& o) { o.calibration_error.camera_rotation_deg = -0.1; })
                .find("calibration_error.camera_rotation_deg"), std::string::npos);
  EXPECT_NE(message([](SequenceOptions& o) { o.calibration_error.lidar_translation_m = 2; })
                .find("calibration_error.lidar_translation_m"), std::string::npos);
  EXPECT_NE(message([](SequenceOptions& o) { o.lidar_clock_offset_ns = 2'000'000'000; })
                .find("sequence.lidar_clock_offset_ns"), std::string::npos);
}

}  // namespace
}  // namespace omnislam::sim
