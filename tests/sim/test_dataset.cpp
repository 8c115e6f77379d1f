// The dataset folder written by write_dataset round-trips through
// independent readers: common/eval (EuRoC and TUM ground truth), the rig and
// Kalibr readers (common/camera), yaml-cpp (sensor.yaml, simulation.yaml),
// OpenCV imread (PNG sizes and pixels) and raw float32 reads (LiDAR .bin).
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <yaml-cpp/yaml.h>

#include "common/camera/rig_io.hpp"
#include "common/eval/trajectory_io.hpp"
#include "fusion/sim/dataset_writer.hpp"

namespace omnislam::sim {
namespace {
namespace fs = std::filesystem;

std::vector<std::string> lines(const fs::path& p) {
  std::ifstream in(p);
  std::vector<std::string> out;
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

YAML::Node load_euroc_yaml(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  if (text.rfind("%YAML", 0) == 0) text = text.substr(text.find('\n') + 1);  // OpenCV directive
  return YAML::Load(text);
}

Eigen::Matrix4d T_BS(const YAML::Node& n) {
  const auto d = n["T_BS"]["data"].as<std::vector<double>>();
  EXPECT_EQ(d.size(), 16u);
  Eigen::Matrix4d T;
  for (int i = 0; i < 16; ++i) T(i / 4, i % 4) = d[i];
  return T;
}

class DatasetFolder : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("omnislam_test_sim_dataset_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(DatasetFolder, RoundTripsThroughIndependentReaders) {
  SequenceOptions o;
  o.rig = *make_preset("nuscenes6", 0.1);
  o.rig.rig.cameras.resize(3);
  o.rig.lidar.azimuth_steps = 256;
  o.duration_s = 0.5;
  o.lidar_offset_ns = 3'000'000;
  o.seed = 4;
  auto seq = Sequence::create(o);
  ASSERT_TRUE(seq) << seq.message();
  DatasetWriteOptions w;
  w.depth_maps = true;
  std::int64_t last_done = 0;
  w.progress = [&](std::int64_t done, std::int64_t total) {
    EXPECT_GT(done, last_done);
    EXPECT_EQ(total, 10);
    last_done = done;
  };
  ASSERT_TRUE(write_dataset(*seq, dir_.string(), w));
  EXPECT_EQ(last_done, 10);
  const auto& traj = seq->trajectory();

  // Rig files.
  auto rig = read_rig_yaml((dir_ / "rig.yaml").string());
  ASSERT_TRUE(rig) << rig.message();
  ASSERT_EQ(rig->cameras.size(), 3u);
  ASSERT_TRUE(rig->lidar);
  EXPECT_TRUE(rig->lidar->T_rig_lidar.isApprox(o.rig.rig.lidar->T_rig_lidar, 1e-15));
  KalibrReadOptions ko;
  ko.T_rig_cam0 = o.rig.rig.cameras[0].T_rig_cam;
  auto chain = read_kalibr_camchain((dir_ / "camchain.yaml").string(), ko);
  ASSERT_TRUE(chain) << chain.message();
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_TRUE(chain->cameras[i].T_rig_cam.isApprox(o.rig.rig.cameras[i].T_rig_cam, 1e-9)) << i;
    EXPECT_EQ(chain->cameras[i].camera.model().params_vector(),
              o.rig.rig.cameras[i].camera.model().params_vector());
  }

  // Rig ground truth: EuRoC and TUM agree with each other and the trajectory.
  auto euroc = eval::read_euroc((dir_ / "mav0/state_groundtruth_estimate0/data.csv").string());
  ASSERT_TRUE(euroc) << euroc.message();
  auto tum = eval::read_tum((dir_ / "groundtruth_tum.txt").string());
  ASSERT_TRUE(tum) << tum.message();
  ASSERT_EQ(euroc->size(), 51u);  // 0.5 s at 100 Hz, both ends
  ASSERT_EQ(tum->size(), euroc->size());
  for (std::size_t i = 0; i < euroc->size(); ++i) {
    const auto& e = euroc->poses[i];
    EXPECT_EQ(e.stamp, traj.start_ns() + static_cast<TimeNs>(i) * 10'000'000);
    EXPECT_NEAR(static_cast<double>(tum->poses[i].stamp - e.stamp), 0.0, 1000.0);  // TUM s with 9 decimals
    const Eigen::Isometry3d T = traj.T_world_rig(e.stamp);
    EXPECT_LT((e.T_world_body.translation() - T.translation()).norm(), 1e-8);
    EXPECT_LT((e.T_world_body.linear() - T.linear()).norm(), 1e-10);
    EXPECT_LT((tum->poses[i].T_world_body.matrix() - e.T_world_body.matrix()).norm(), 1e-9);
  }
  // Velocity column = finite difference of the positions.
  const auto gt_lines = lines(dir_ / "mav0/state_groundtruth_estimate0/data.csv");
  ASSERT_EQ(gt_lines.size(), 52u);
  {
    std::stringstream ss(gt_lines[10]);
    std::vector<double> cols;
    for (std::string c; std::getline(ss, c, ',');) cols.push_back(std::stod(c));
    ASSERT_EQ(cols.size(), 17u);
    const Eigen::Vector3d fd = (euroc->poses[10].T_world_body.translation() - euroc->poses[8].T_world_body.translation()) / 0.02;
    EXPECT_LT((Eigen::Vector3d(cols[8], cols[9], cols[10]) - fd).norm(), 0.05);
  }

  // Cameras: data.csv, PNGs, depth, per-camera ground truth, sensor.yaml.
  for (int i = 0; i < 3; ++i) {
    const fs::path cam = dir_ / "mav0" / ("cam" + std::to_string(i));
    const auto csv = lines(cam / "data.csv");
    ASSERT_EQ(csv.size(), 6u);
    EXPECT_EQ(csv[0], "#timestamp [ns],filename");
    auto gt = eval::read_euroc((dir_ / ("groundtruth_cam" + std::to_string(i) + ".csv")).string());
    ASSERT_TRUE(gt) << gt.message();
    ASSERT_EQ(gt->size(), 5u);
    for (int k = 0; k < 5; ++k) {
      const TimeNs stamp = seq->frame_stamp_ns(k);
      EXPECT_EQ(csv[k + 1], std::to_string(stamp) + "," + std::to_string(stamp) + ".png");
      const cv::Mat img = cv::imread((cam / "data" / (std::to_string(stamp) + ".png")).string(), cv::IMREAD_UNCHANGED);
      ASSERT_FALSE(img.empty());
      EXPECT_EQ(img.type(), CV_8UC1);
      EXPECT_EQ(img.cols, rig->cameras[i].camera.width());
      EXPECT_EQ(img.rows, rig->cameras[i].camera.height());
      const Frame f = seq->frame(k, true);
      EXPECT_EQ(0, std::memcmp(img.data, f.images[i].pixels.data(), f.images[i].pixels.size()));
      const cv::Mat depth = cv::imread((cam / "depth" / (std::to_string(stamp) + ".png")).string(), cv::IMREAD_UNCHANGED);
      ASSERT_EQ(depth.type(), CV_16UC1);
      const int u = img.cols / 2, v = img.rows * 3 / 4;  // on the ground
      ASSERT_TRUE(std::isfinite(f.ranges[i].at(u, v)));
      EXPECT_NEAR(depth.at<std::uint16_t>(v, u) * 1e-3, f.ranges[i].at(u, v), 0.0006);
      EXPECT_EQ(gt->poses[k].stamp, stamp);
      const Eigen::Isometry3d T_world_cam = traj.T_world_rig(stamp) * o.rig.rig.cameras[i].T_rig_cam;
      EXPECT_LT((gt->poses[k].T_world_body.matrix() - T_world_cam.matrix()).norm(), 1e-8);
    }
    const YAML::Node s = load_euroc_yaml(cam / "sensor.yaml");
    EXPECT_EQ(s["sensor_type"].as<std::string>(), "camera");
    EXPECT_LT((T_BS(s) - o.rig.rig.cameras[i].T_rig_cam.matrix()).norm(), 1e-15);
    EXPECT_EQ(s["resolution"].as<std::vector<int>>()[0], rig->cameras[i].camera.width());
    EXPECT_EQ(s["camera_model"].as<std::string>(), "pinhole");
    EXPECT_EQ(s["distortion_model"].as<std::string>(), "radtan");
    EXPECT_EQ(s["rate_hz"].as<double>(), 10.0);
  }

  // LiDAR: data.csv, .bin records, sensor.yaml.
  const fs::path lidar = dir_ / "mav0/lidar0";
  const auto csv = lines(lidar / "data.csv");
  ASSERT_EQ(csv.size(), 6u);
  for (int k = 0; k < 5; ++k) {
    const TimeNs stamp = seq->scan_stamp_ns(k);
    EXPECT_EQ(stamp, seq->frame_stamp_ns(k) + 3'000'000);
    EXPECT_EQ(csv[k + 1], std::to_string(stamp) + "," + std::to_string(stamp) + ".bin");
    const fs::path bin = lidar / "data" / (std::to_string(stamp) + ".bin");
    const auto bytes = fs::file_size(bin);
    ASSERT_EQ(bytes % 20, 0u);
    std::vector<float> rec(bytes / 4);
    std::ifstream(bin, std::ios::binary).read(reinterpret_cast<char*>(rec.data()), bytes);
    const LidarScan scan = seq->scan(k);
    ASSERT_EQ(rec.size(), scan.size() * 5);
    for (std::size_t j = 0; j < scan.size(); j += 37) {
      EXPECT_EQ(rec[5 * j + 0], scan.p_lidar[j].x());
      EXPECT_EQ(rec[5 * j + 2], scan.p_lidar[j].z());
      EXPECT_EQ(rec[5 * j + 3], scan.intensity[j]);
      EXPECT_EQ(rec[5 * j + 4], scan.time_s[j]);
    }
  }
  const YAML::Node ls = load_euroc_yaml(lidar / "sensor.yaml");
  EXPECT_EQ(ls["sensor_type"].as<std::string>(), "lidar");
  EXPECT_EQ(ls["beams"].as<int>(), 32);
  EXPECT_LT((T_BS(ls) - o.rig.rig.lidar->T_rig_lidar.matrix()).norm(), 1e-15);

  // simulation.yaml is valid YAML with the options used.
  const YAML::Node sim = YAML::LoadFile((dir_ / "simulation.yaml").string());
  EXPECT_EQ(sim["omnislam_simulation_version"].as<int>(), kDatasetVersion);
  EXPECT_EQ(sim["seed"].as<std::uint64_t>(), 4u);
  EXPECT_EQ(sim["frames"].as<int>(), 5);
  EXPECT_EQ(sim["lidar_offset_ns"].as<std::int64_t>(), 3'000'000);
  EXPECT_EQ(sim["trajectory"]["kind"].as<std::string>(), "loop");
}

TEST_F(DatasetFolder, EquisolidRigHasNoCamchainAndSaysWhy) {
  SequenceOptions o;
  o.rig = *make_preset("theta_dual", 0.1);
  o.rig.rig.lidar.reset();
  o.duration_s = 0.2;
  auto seq = Sequence::create(o);
  ASSERT_TRUE(seq);
  ASSERT_TRUE(write_dataset(*seq, dir_.string()));
  EXPECT_FALSE(fs::exists(dir_ / "camchain.yaml"));
  EXPECT_FALSE(fs::exists(dir_ / "mav0/lidar0"));
  const YAML::Node sim = YAML::LoadFile((dir_ / "simulation.yaml").string());
  EXPECT_NE(sim["camchain"].as<std::string>().find("not written"), std::string::npos);
  const YAML::Node s = load_euroc_yaml(dir_ / "mav0/cam1/sensor.yaml");
  EXPECT_EQ(s["camera_model"].as<std::string>(), "equisolid");
  EXPECT_EQ(s["intrinsics"].as<std::vector<double>>(), o.rig.rig.cameras[1].camera.model().params_vector());
  EXPECT_NEAR(s["max_angle_deg"].as<double>(), 95.0, 1e-9);
}

TEST_F(DatasetFolder, StopFlagInterruptsWithAConsistentPartialFolder) {
  SequenceOptions o;
  o.rig = *make_preset("stereo_pinhole", 0.1);
  o.duration_s = 1.0;
  auto seq = Sequence::create(o);
  ASSERT_TRUE(seq);
  std::atomic<bool> stop{false};
  DatasetWriteOptions w;
  w.stop = &stop;
  w.progress = [&](std::int64_t done, std::int64_t) { if (done >= 6) stop = true; };
  const Status s = write_dataset(*seq, dir_.string(), w);
  ASSERT_FALSE(s);
  EXPECT_NE(s.message().find("interrupted"), std::string::npos);
  const auto csv = lines(dir_ / "mav0/cam0/data.csv");
  EXPECT_EQ(csv.size(), 4u);  // header + 3 frames, each with its PNG
  for (std::size_t i = 1; i < csv.size(); ++i) {
    EXPECT_TRUE(fs::exists(dir_ / "mav0/cam0/data" / csv[i].substr(csv[i].find(',') + 1)));
  }
}

TEST_F(DatasetFolder, UnwritableOutputNamesThePath) {
  SequenceOptions o;
  o.rig = *make_preset("stereo_pinhole", 0.1);
  o.duration_s = 0.1;
  auto seq = Sequence::create(o);
  ASSERT_TRUE(seq);
  std::ofstream(dir_.string() + "_file") << "x";  // a file where a folder should go
  const std::string bad = dir_.string() + "_file/sub";
  const Status s = write_dataset(*seq, bad);
  ASSERT_FALSE(s);
  EXPECT_NE(s.message().find(dir_.string() + "_file"), std::string::npos) << s.message();
  fs::remove(dir_.string() + "_file");
}

}  // namespace
}  // namespace omnislam::sim
