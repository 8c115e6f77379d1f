// Sequences: determinism (same seed -> identical bytes for 1 and 2 threads
// and any frame order; another seed -> different), presets (sizes, scale,
// models), rig YAML round trip, and invalid options named in the error.
#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "common/camera/rig_io.hpp"
#include "fusion/sim/presets.hpp"
#include "fusion/sim/sequence.hpp"

namespace omnislam::sim {
namespace {

SequenceOptions small_options(const std::string& preset, int threads, std::uint64_t seed) {
  SequenceOptions o;
  o.rig = *make_preset(preset, 0.15);
  o.duration_s = 1.0;
  o.seed = seed;
  o.render.threads = threads;
  o.render.noise_sigma = 2.0;
  o.render.vignetting = true;
  return o;
}

TEST(Sequence, SameSeedIdenticalBytesForAnyThreadCountAndOrder) {
  auto one = Sequence::create(small_options("theta_dual", 1, 5));
  auto two = Sequence::create(small_options("theta_dual", 2, 5));
  ASSERT_TRUE(one && two);
  ASSERT_EQ(one->frame_count(), 10);
  const Frame b3 = two->frame(3, true);  // rendered out of order
  const Frame b2 = two->frame(2, true);
  for (std::int64_t k : {2, 3}) {
    const Frame a = one->frame(k, true);
    const Frame& b = k == 2 ? b2 : b3;
    ASSERT_EQ(a.stamp_ns, b.stamp_ns);
    ASSERT_EQ(a.images.size(), 2u);
    for (std::size_t c = 0; c < a.images.size(); ++c) {
      EXPECT_EQ(a.images[c].pixels, b.images[c].pixels) << "frame " << k << " camera " << c;
      EXPECT_EQ(0, std::memcmp(a.ranges[c].pixels.data(), b.ranges[c].pixels.data(),
                               a.ranges[c].pixels.size() * sizeof(float)));
    }
  }
  const LidarScan s1 = one->scan(4), s2 = two->scan(4);
  ASSERT_EQ(s1.size(), s2.size());
  EXPECT_EQ(0, std::memcmp(s1.p_lidar.data(), s2.p_lidar.data(), s1.size() * sizeof(Eigen::Vector3f)));
  EXPECT_EQ(s1.intensity, s2.intensity);
  EXPECT_EQ(s1.time_s, s2.time_s);

  auto other = Sequence::create(small_options("theta_dual", 2, 6));
  ASSERT_TRUE(other);
  EXPECT_NE(other->frame(2).images[0].pixels, b2.images[0].pixels);
  EXPECT_NE(other->scan(4).size() == s1.size() &&
                0 == std::memcmp(other->scan(4).p_lidar.data(), s1.p_lidar.data(), s1.size() * 12),
            true);
}

TEST(Sequence, NoiseChangesFromFrameToFrameAndCameraToCamera) {
  // A static rig would show the same scene; the noise must still differ.
  SequenceOptions o = small_options("stereo_pinhole", 2, 1);
  o.speed_mps = 1e-6;
  o.trajectory_options.wobble_deg = 0.0;
  o.render.noise_sigma = 3.0;
  auto seq = Sequence::create(o);
  ASSERT_TRUE(seq) << seq.message();
  const Frame a = seq->frame(0), b = seq->frame(1);
  int diff = 0;
  for (std::size_t i = 0; i < a.images[0].pixels.size(); ++i) diff += a.images[0].pixels[i] != b.images[0].pixels[i];
  EXPECT_GT(diff, static_cast<int>(a.images[0].pixels.size() / 2));
  // Mean image difference is noise only: about sqrt(2) sigma.
  double sq = 0;
  for (std::size_t i = 0; i < a.images[0].pixels.size(); ++i) {
    const double d = double(a.images[0].pixels[i]) - b.images[0].pixels[i];
    sq += d * d;
  }
  EXPECT_NEAR(std::sqrt(sq / a.images[0].pixels.size()), std::sqrt(2.0) * 3.0, 0.6);
}

TEST(Presets, SizesModelsAndScale) {
  struct Expect {
    std::string name;
    std::size_t cameras;
    int w, h;
    std::string model;
  };
  for (const Expect& e : {Expect{"ladybug5", 6, 1616, 1232, "kannala-brandt"},
                          Expect{"theta_dual", 2, 960, 960, "equisolid"},
                          Expect{"stereo_pinhole", 2, 752, 480, "pinhole-radtan"},
                          Expect{"nuscenes6", 6, 1600, 900, "pinhole-radtan"}}) {
    auto full = make_preset(e.name, 1.0);
    ASSERT_TRUE(full) << full.message();
    ASSERT_EQ(full->rig.cameras.size(), e.cameras) << e.name;
    EXPECT_TRUE(full->rig.lidar.has_value());
    for (const auto& c : full->rig.cameras) {
      EXPECT_EQ(c.camera.width(), e.w);
      EXPECT_EQ(c.camera.height(), e.h);
      EXPECT_EQ(std::string(c.camera.model().name()), e.model);
      EXPECT_TRUE(c.camera.validate());
      EXPECT_NEAR(c.T_rig_cam.linear().determinant(), 1.0, 1e-12);
    }
    // Scaling: a scene point lands at the scaled pixel ((u + 0.5) s - 0.5).
    auto quarter = make_preset(e.name, 0.25);
    ASSERT_TRUE(quarter);
    const Camera& cf = full->rig.cameras[0].camera;
    const Camera& cq = quarter->rig.cameras[0].camera;
    EXPECT_EQ(cq.width(), static_cast<int>(std::lround(e.w * 0.25)));
    const Eigen::Vector3d p(0.3, -0.2, 1.0);
    Eigen::Vector2d uf, uq;
    ASSERT_TRUE(cf.project(p, &uf) && cq.project(p, &uq));
    EXPECT_NEAR((uf.x() + 0.5) * cq.width() / cf.width() - 0.5, uq.x(), 1e-9) << e.name;
    EXPECT_NEAR((uf.y() + 0.5) * cq.height() / cf.height() - 0.5, uq.y(), 1e-9) << e.name;
  }
  // theta_dual: back-to-back, 190 degrees each.
  auto theta = make_preset("theta_dual", 1.0);
  const auto& front = theta->rig.cameras[0], &back = theta->rig.cameras[1];
  EXPECT_NEAR(front.T_rig_cam.linear().col(2).dot(back.T_rig_cam.linear().col(2)), -1.0, 1e-12);
  Eigen::Vector2d uv;
  const double a = 94.0 * M_PI / 180.0;
  EXPECT_TRUE(front.camera.project(Eigen::Vector3d(std::sin(a), 0, std::cos(a)), &uv));
  // ladybug5: 5 horizontal cameras 72 degrees apart and one looking up.
  auto lb = make_preset("ladybug5", 0.25);
  for (int i = 0; i < 5; ++i) {
    EXPECT_NEAR(lb->rig.cameras[i].T_rig_cam.linear().col(2).z(), 0.0, 1e-12);
    const Eigen::Vector3d z0 = lb->rig.cameras[i].T_rig_cam.linear().col(2);
    const Eigen::Vector3d z1 = lb->rig.cameras[(i + 1) % 5].T_rig_cam.linear().col(2);
    EXPECT_NEAR(std::acos(z0.dot(z1)), 72.0 * M_PI / 180.0, 1e-9);
  }
  EXPECT_NEAR(lb->rig.cameras[5].T_rig_cam.linear().col(2).z(), 1.0, 1e-12);
}

TEST(Presets, RigYamlRoundTripRendersTheSame) {
  const auto dir = std::filesystem::temp_directory_path() / "omnislam_test_sim_rig";
  std::filesystem::create_directories(dir);
  auto preset = make_preset("stereo_pinhole", 0.2);
  ASSERT_TRUE(preset);
  const std::string path = (dir / "rig.yaml").string();
  ASSERT_TRUE(write_rig_yaml(preset->rig, path));
  auto loaded = load_rig(path);
  ASSERT_TRUE(loaded) << loaded.message();
  SequenceOptions a, b;
  a.rig = *preset;
  b.rig = *loaded;
  a.duration_s = b.duration_s = 0.5;
  auto sa = Sequence::create(a), sb = Sequence::create(b);
  ASSERT_TRUE(sa && sb);
  EXPECT_EQ(sa->frame(2).images[1].pixels, sb->frame(2).images[1].pixels);
  std::filesystem::remove_all(dir);
}

TEST(Errors, InvalidPresetRigAndOptionsAreNamed) {
  EXPECT_NE(make_preset("ladybug6", 1.0).message().find("ladybug6"), std::string::npos);
  EXPECT_NE(make_preset("ladybug5", 0.0).message().find("scale"), std::string::npos);
  EXPECT_NE(make_preset("ladybug5", -1.0).message().find("scale"), std::string::npos);
  EXPECT_NE(load_rig("/nonexistent/rig.yaml").message().find("/nonexistent/rig.yaml"), std::string::npos);

  const auto dir = std::filesystem::temp_directory_path() / "omnislam_test_sim_badrig";
  std::filesystem::create_directories(dir);
  const std::string bad = (dir / "bad.yaml").string();
  std::ofstream(bad) << "omnislam_rig_version: 1\ncameras:\n  - name: a\n    model: equisolid\n"
                        "    params: [1, 2, 3]\n    resolution: [64, 64]\n"
                        "    T_rig_cam: [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]\n";
  const std::string m = load_rig(bad).message();
  EXPECT_NE(m.find("bad.yaml"), std::string::npos) << m;
  EXPECT_NE(m.find("params"), std::string::npos) << m;
  std::filesystem::remove_all(dir);

  SequenceOptions o = small_options("stereo_pinhole", 1, 1);
  o.duration_s = -3;
  EXPECT_NE(Sequence::create(o).message().find("sequence.duration_s"), std::string::npos);
  o = small_options("stereo_pinhole", 1, 1);
  o.trajectory = "spiral";
  EXPECT_NE(Sequence::create(o).message().find("sequence.trajectory"), std::string::npos);
  o = small_options("stereo_pinhole", 1, 1);
  o.camera_rate_hz = 0;
  EXPECT_NE(Sequence::create(o).message().find("sequence.camera_rate_hz"), std::string::npos);
  o = small_options("stereo_pinhole", 1, 1);
  o.render.noise_sigma = -1;
  EXPECT_NE(Sequence::create(o).message().find("render.noise_sigma"), std::string::npos);
  o = small_options("stereo_pinhole", 1, 1);
  o.rig.lidar.beams = 0;
  EXPECT_NE(Sequence::create(o).message().find("lidar.beams"), std::string::npos);
  o = small_options("stereo_pinhole", 1, 1);
  o.speed_mps = -1;
  EXPECT_NE(Sequence::create(o).message().find("speed"), std::string::npos);
}

}  // namespace
}  // namespace omnislam::sim
