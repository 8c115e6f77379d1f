// Small synthetic datasets written the way the simulator ([C]) and real
// datasets lay them out, for the dataset, convert and replay tests. Images
// are written with OpenCV (the independent codec), scans as float32 records.
#pragma once

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "common/camera/rig_io.hpp"

namespace omnislam::testing {

namespace fs = std::filesystem;

inline std::vector<std::uint8_t> file_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::vector<std::uint8_t>(std::istreambuf_iterator<char>(in), {});
}

/// Image of camera `cam` at frame `k`: deterministic pixels.
inline cv::Mat test_image(int cam, int k, int width, int height, bool colour) {
  cv::Mat m(height, width, colour ? CV_8UC3 : CV_8UC1);
  for (int v = 0; v < height; ++v)
    for (int u = 0; u < width * m.channels(); ++u)
      m.ptr<std::uint8_t>(v)[u] = static_cast<std::uint8_t>(u * 3 + v * 7 + k * 11 + cam * 50);
  return m;
}

struct TestScanPoint {
  float x, y, z, intensity, time_s;
};
/// Scan k: n points; times are the float nearest to a whole number of ns
/// (what a sensor clock in ns gives), from 0 to ~0.1 s.
inline std::vector<TestScanPoint> test_scan(int k, int n) {
  std::vector<TestScanPoint> p(n);
  for (int i = 0; i < n; ++i) {
    p[i] = {0.5f * i + k, -0.25f * i, 1.0f + 0.01f * i, static_cast<float>((i * 13 + k) % 256),
            static_cast<float>(static_cast<double>(i) * 1e-5 + k * 1e-9)};
  }
  return p;
}

inline Rig test_rig(int num_cameras, int width, int height, bool lidar) {
  Rig rig;
  for (int i = 0; i < num_cameras; ++i) {
    RigCamera rc;
    rc.name = "cam" + std::to_string(i);
    auto m = make_camera_model("pinhole-radtan", {40.0 + i, 41.0, width / 2.0, height / 2.0, 0.01, -0.002, 0.0, 0.0});
    rc.camera = Camera(*m, width, height);
    rc.T_rig_cam = Eigen::Isometry3d::Identity();
    rc.T_rig_cam.translation() = Eigen::Vector3d(0.1 * i, 0, 0);
    rc.T_rig_cam.linear() = Eigen::AngleAxisd(0.3 * i, Eigen::Vector3d::UnitY()).toRotationMatrix();
    rig.cameras.push_back(rc);
  }
  if (lidar) {
    RigLidar l;
    l.name = "lidar0";
    l.T_rig_lidar.translation() = Eigen::Vector3d(0, 0, 0.2);
    rig.lidar = l;
  }
  return rig;
}

struct FolderSpec {
  int cameras = 2;
  int frames = 4;
  int width = 32;
  int height = 24;
  bool colour = false;
  int scans = 2;  ///< 0: no lidar0
  int points = 50;
  TimeNs t0 = 1'700'000'000'000'000'000;
  TimeNs frame_dt = 50'000'000;  ///< 20 Hz
  bool rig_yaml = true;
};

/// Writes <root>/rig.yaml, camchain.yaml, mav0/cam<i>/{data.csv,data/*.png},
/// mav0/lidar0/{data.csv,data/*.bin} as the simulator does.
inline void write_euroc_folder(const fs::path& root, const FolderSpec& s) {
  fs::remove_all(root);
  fs::create_directories(root / "mav0");
  const Rig rig = test_rig(s.cameras, s.width, s.height, s.scans > 0);
  if (s.rig_yaml) {
    (void)write_rig_yaml(rig, (root / "rig.yaml").string());
    (void)write_kalibr_camchain(rig, (root / "camchain.yaml").string());
  }
  for (int c = 0; c < s.cameras; ++c) {
    const fs::path dir = root / "mav0" / ("cam" + std::to_string(c));
    fs::create_directories(dir / "data");
    std::ofstream csv(dir / "data.csv");
    csv << "#timestamp [ns],filename\n";
    for (int k = 0; k < s.frames; ++k) {
      const TimeNs t = s.t0 + k * s.frame_dt;
      cv::imwrite((dir / "data" / (std::to_string(t) + ".png")).string(),
                  test_image(c, k, s.width, s.height, s.colour));
      csv << t << "," << t << ".png\n";
    }
  }
  if (s.scans > 0) {
    const fs::path dir = root / "mav0" / "lidar0";
    fs::create_directories(dir / "data");
    std::ofstream csv(dir / "data.csv");
    csv << "#timestamp [ns],filename\n";
    for (int k = 0; k < s.scans; ++k) {
      const TimeNs t = s.t0 + k * 100'000'000 + 10'000'000;
      const auto pts = test_scan(k, s.points);
      std::ofstream(dir / "data" / (std::to_string(t) + ".bin"), std::ios::binary)
          .write(reinterpret_cast<const char*>(pts.data()), pts.size() * sizeof(TestScanPoint));
      csv << t << "," << t << ".bin\n";
    }
  }
}

}  // namespace omnislam::testing
