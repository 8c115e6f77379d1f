// Calibration files as people have them (docs/datasets.md): Kalibr's
// camchain-imucam.yaml (T_cam_imu: the rig frame is the IMU/body frame),
// EuRoC's mav0/lidar0/sensor.yaml (T_BS) and a LiDAR-camera extrinsics file
// next to the camchain. Small generated files; every pose is compared with
// the closed form composed here from the 4x4 matrices written to the files
// (general 4x4 inverse and products, not the readers' Isometry algebra).
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <sstream>

#include "common/camera/rig_io.hpp"
#include "common/dataset/dataset.hpp"
#include "tests/dataset/dataset_fixtures.hpp"

using namespace omnislam;
using namespace omnislam::testing;

namespace {

using M4 = Eigen::Matrix4d;

fs::path temp_dir(const std::string& name) {
  const fs::path p = fs::path(::testing::TempDir()) / ("omnislam_calib_" + name);
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

M4 pose(double angle, Eigen::Vector3d axis, Eigen::Vector3d t) {
  M4 m = M4::Identity();
  m.topLeftCorner<3, 3>() = Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
  m.topRightCorner<3, 1>() = t;
  return m;
}

// Full precision, so the file holds exactly the matrix the test composes.
std::string num(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}
/// Kalibr layout: 4 rows of 4 numbers.
std::string rows(const M4& m, const std::string& indent) {
  std::ostringstream s;
  for (int r = 0; r < 4; ++r) {
    s << indent << "- [";
    for (int c = 0; c < 4; ++c) s << (c ? ", " : "") << num(m(r, c));
    s << "]\n";
  }
  return s.str();
}
/// EuRoC layout: {cols: 4, rows: 4, data: [16, row-major]}.
std::string euroc(const M4& m, const std::string& indent) {
  std::ostringstream s;
  s << indent << "cols: 4\n" << indent << "rows: 4\n" << indent << "data: [";
  for (int k = 0; k < 16; ++k) s << (k ? ", " : "") << num(m(k / 4, k % 4));
  s << "]\n";
  return s.str();
}

std::string kalibr_cam(int n, const M4* T_cam_imu, const M4* T_cn_cnm1) {
  std::ostringstream s;
  s << "cam" << n << ":\n"
    << "  camera_model: pinhole\n  distortion_model: radtan\n"
    << "  distortion_coeffs: [0.01, -0.002, 0.0, 0.0]\n"
    << "  intrinsics: [40.0, 41.0, 16.0, 12.0]\n  resolution: [32, 24]\n"
    << "  rostopic: /cam" << n << "/image_raw\n";
  if (T_cam_imu) s << "  T_cam_imu:\n" << rows(*T_cam_imu, "  ");
  if (T_cn_cnm1) s << "  T_cn_cnm1:\n" << rows(*T_cn_cnm1, "  ");
  if (T_cam_imu) s << "  timeshift_cam_imu: 0.0012\n";
  return s.str();
}

void write(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << text;
}

std::string sensor_yaml(const M4& T_BS, const std::string& type) {
  return "%YAML:1.0\nsensor_type: " + type + "\ncomment: test\nT_BS:\n" + euroc(T_BS, "  ") + "rate_hz: 10\n";
}

void expect_pose(const Eigen::Isometry3d& got, const M4& want, const std::string& what) {
  EXPECT_LT((got.matrix() - want).cwiseAbs().maxCoeff(), 1e-12) << what << "\ngot\n"
                                                                 << got.matrix() << "\nwant\n" << want;
}

dataset::DatasetOptions collecting(std::vector<std::string>* w) {
  dataset::DatasetOptions o;
  o.on_warning = [w](const std::string& m) { w->push_back(m); };
  return o;
}

/// The calibration event of an EuRoC folder (the first event).
dataset::CalibrationEvent first_calibration(const fs::path& root, std::vector<std::string>* warnings) {
  auto r = dataset::open_euroc(root.string(), collecting(warnings));
  EXPECT_TRUE(r.ok()) << r.message();
  if (!r.ok()) return {};
  auto e = (*r)->next();
  EXPECT_TRUE(e.ok() && *e);
  if (!e.ok() || !*e) return {};
  return std::get<dataset::CalibrationEvent>(**e);
}

bool any_contains(const std::vector<std::string>& v, const std::string& s) {
  for (const auto& x : v)
    if (x.find(s) != std::string::npos) return true;
  return false;
}

const M4 kCam0Imu = pose(0.7, {1, -2, 0.5}, {0.05, -0.02, 0.11});
const M4 kCam1Cam0 = pose(-0.4, {0.2, 1, 0.1}, {-0.11, 0.003, 0.01});
const M4 kBodyLidar = pose(1.9, {0, 0.3, 1}, {0.3, 0.1, -0.25});

/// An EuRoC folder with 2 cameras and a LiDAR but no calibration files.
fs::path folder(const std::string& name) {
  const fs::path root = temp_dir(name);
  FolderSpec spec;
  spec.rig_yaml = false;
  spec.frames = 1;
  spec.scans = 1;
  spec.points = 3;
  write_euroc_folder(root, spec);
  return root;
}

}  // namespace

TEST(KalibrImuCam, TCamImuMakesTheRigFrameTheImuFrame) {
  const fs::path dir = temp_dir("imucam");
  const M4 kCam1Imu = kCam1Cam0 * kCam0Imu;
  write(dir / "camchain-imucam.yaml",
        kalibr_cam(0, &kCam0Imu, nullptr) + kalibr_cam(1, &kCam1Imu, &kCam1Cam0));
  std::string frame;
  auto rig = read_kalibr_camchain((dir / "camchain-imucam.yaml").string(), {}, &frame);
  ASSERT_TRUE(rig.ok()) << rig.message();
  EXPECT_EQ(frame, "imu (Kalibr T_cam_imu)");
  ASSERT_EQ(rig->cameras.size(), 2u);
  expect_pose(rig->cameras[0].T_rig_cam, kCam0Imu.inverse(), "T_imu_cam0");
  expect_pose(rig->cameras[1].T_rig_cam, kCam1Imu.inverse(), "T_imu_cam1");

  // A camera with only T_cn_cnm1 is chained from the previous one.
  write(dir / "chained.yaml", kalibr_cam(0, &kCam0Imu, nullptr) + kalibr_cam(1, nullptr, &kCam1Cam0));
  rig = read_kalibr_camchain((dir / "chained.yaml").string());
  ASSERT_TRUE(rig.ok()) << rig.message();
  expect_pose(rig->cameras[1].T_rig_cam, (kCam1Cam0 * kCam0Imu).inverse(), "T_imu_cam1 chained");

  // Without T_cam_imu the rig frame stays cam0's.
  write(dir / "camchain.yaml", kalibr_cam(0, nullptr, nullptr) + kalibr_cam(1, nullptr, &kCam1Cam0));
  rig = read_kalibr_camchain((dir / "camchain.yaml").string(), {}, &frame);
  ASSERT_TRUE(rig.ok()) << rig.message();
  EXPECT_EQ(frame, "cam0");
  expect_pose(rig->cameras[0].T_rig_cam, M4::Identity(), "T_cam0_cam0");
  expect_pose(rig->cameras[1].T_rig_cam, kCam1Cam0.inverse(), "T_cam0_cam1");
}

TEST(KalibrImuCam, InconsistentOrPartialTCamImuIsAnErrorNamingTheKey) {
  const fs::path dir = temp_dir("imucam_bad");
  const M4 wrong = pose(0.01, {0, 0, 1}, {0, 0, 0}) * kCam1Cam0 * kCam0Imu;
  write(dir / "disagree.yaml", kalibr_cam(0, &kCam0Imu, nullptr) + kalibr_cam(1, &wrong, &kCam1Cam0));
  auto rig = read_kalibr_camchain((dir / "disagree.yaml").string());
  ASSERT_FALSE(rig.ok());
  EXPECT_NE(rig.message().find("disagree.yaml: cam1.T_cam_imu: disagrees with T_cn_cnm1"), std::string::npos)
      << rig.message();

  const M4 cam1 = kCam1Cam0 * kCam0Imu;
  write(dir / "partial.yaml", kalibr_cam(0, nullptr, nullptr) + kalibr_cam(1, &cam1, &kCam1Cam0));
  rig = read_kalibr_camchain((dir / "partial.yaml").string());
  ASSERT_FALSE(rig.ok());
  EXPECT_NE(rig.message().find("partial.yaml: cam1.T_cam_imu: given for this camera but not for cam0"),
            std::string::npos)
      << rig.message();

  write(dir / "nochain.yaml", kalibr_cam(0, nullptr, nullptr) + kalibr_cam(1, nullptr, nullptr));
  rig = read_kalibr_camchain((dir / "nochain.yaml").string());
  ASSERT_FALSE(rig.ok());
  EXPECT_NE(rig.message().find("nochain.yaml: cam1.T_cn_cnm1: missing key"), std::string::npos) << rig.message();
}

TEST(EurocLidar, SensorYamlTbsWithAnImuCamchainIsTRigLidar) {
  const fs::path root = folder("lidar_imu");
  const M4 kCam1Imu = kCam1Cam0 * kCam0Imu;
  write(root / "camchain.yaml", kalibr_cam(0, &kCam0Imu, nullptr) + kalibr_cam(1, &kCam1Imu, &kCam1Cam0));
  write(root / "mav0" / "lidar0" / "sensor.yaml", sensor_yaml(kBodyLidar, "lidar"));
  std::vector<std::string> warnings;
  const auto cal = first_calibration(root, &warnings);
  EXPECT_EQ(cal.rig_frame, "imu (Kalibr T_cam_imu)");
  ASSERT_TRUE(cal.rig.lidar.has_value());
  expect_pose(cal.rig.lidar->T_rig_lidar, kBodyLidar, "T_imu_lidar = T_BS");
  expect_pose(cal.rig.cameras.at(1).T_rig_cam, kCam1Imu.inverse(), "T_imu_cam1");
  EXPECT_NE(cal.lidar_source.find("mav0/lidar0/sensor.yaml (T_BS)"), std::string::npos) << cal.lidar_source;
  EXPECT_FALSE(any_contains(warnings, "own frame")) << ::testing::PrintToString(warnings);
}

TEST(EurocLidar, SensorYamlTbsWithACam0CamchainIsPlacedByCam0Tbs) {
  const fs::path root = folder("lidar_cam0");
  write(root / "camchain.yaml", kalibr_cam(0, nullptr, nullptr) + kalibr_cam(1, nullptr, &kCam1Cam0));
  write(root / "mav0" / "lidar0" / "sensor.yaml", sensor_yaml(kBodyLidar, "lidar"));
  // Without cam0's T_BS the LiDAR cannot be placed in cam0's frame: an error.
  auto r = dataset::open_euroc(root.string());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find((root / "mav0/lidar0/sensor.yaml").string() + ": T_BS is in the body frame"),
            std::string::npos)
      << r.message();
  EXPECT_NE(r.message().find("cam0/sensor.yaml (cam0's T_BS) is missing"), std::string::npos) << r.message();

  const M4 kBodyCam0 = pose(-1.2, {1, 1, 0}, {0.02, 0.07, -0.01});
  write(root / "mav0" / "cam0" / "sensor.yaml", sensor_yaml(kBodyCam0, "camera"));
  std::vector<std::string> warnings;
  const auto cal = first_calibration(root, &warnings);
  EXPECT_EQ(cal.rig_frame, "cam0");
  ASSERT_TRUE(cal.rig.lidar.has_value());
  expect_pose(cal.rig.lidar->T_rig_lidar, kBodyCam0.inverse() * kBodyLidar, "T_cam0_lidar");
}

TEST(EurocLidar, LidarCameraFileNextToTheCamchainInEitherDirectionAndLayout) {
  const fs::path root = folder("lidar_pair");
  write(root / "camchain.yaml", kalibr_cam(0, nullptr, nullptr) + kalibr_cam(1, nullptr, &kCam1Cam0));
  // It wins over mav0/lidar0/sensor.yaml.
  write(root / "mav0" / "lidar0" / "sensor.yaml", sensor_yaml(kBodyLidar, "lidar"));
  const M4 kCam1Lidar = pose(2.2, {0.4, -1, 0.3}, {0.5, -0.3, 0.2});
  write(root / "lidar_camera.yaml", "camera: cam1\nT_lidar_cam:\n" + euroc(kCam1Lidar.inverse(), "  "));
  std::vector<std::string> warnings;
  auto cal = first_calibration(root, &warnings);
  ASSERT_TRUE(cal.rig.lidar.has_value());
  expect_pose(cal.rig.lidar->T_rig_lidar, kCam1Cam0.inverse() * kCam1Lidar, "T_cam0_lidar via cam1");
  EXPECT_NE(cal.lidar_source.find("lidar_camera.yaml (T_cam_lidar of cam1)"), std::string::npos);

  write(root / "lidar_camera.yaml", "T_cam_lidar:\n" + rows(kCam1Lidar, ""));  // cam0, Kalibr rows
  cal = first_calibration(root, &warnings);
  ASSERT_TRUE(cal.rig.lidar.has_value());
  expect_pose(cal.rig.lidar->T_rig_lidar, kCam1Lidar, "T_cam0_lidar");
}

TEST(EurocLidar, BadExtrinsicFilesNameTheFileAndTheKey) {
  const fs::path root = folder("lidar_bad");
  write(root / "camchain.yaml", kalibr_cam(0, nullptr, nullptr));
  const std::string pair = (root / "lidar_camera.yaml").string();
  const M4 T = pose(0.3, {0, 0, 1}, {1, 2, 3});
  const std::pair<std::string, std::string> cases[] = {
      {"camera: cam0\n", pair + ": missing key T_cam_lidar (or T_lidar_cam)"},
      {"T_cam_lidar:\n" + rows(T, "") + "T_lidar_cam:\n" + rows(T, ""), pair + ": both T_cam_lidar and T_lidar_cam"},
      {"camera: cam7\nT_cam_lidar:\n" + rows(T, ""), pair + ": camera: 'cam7' is not a camera of the calibration"},
      {"T_cam_lidar:\n  data: [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0]\n",
       pair + ": T_cam_lidar.data: expected 16 values (row-major 4x4), got 12"},
      {"T_cam_lidar:\n  rows: 3\n  data: [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]\n",
       pair + ": T_cam_lidar.rows: expected 4, got 3"},
      {"T_cam_lidar:\n" + euroc(2.0 * T, "  "), pair + ": T_cam_lidar: last row must be [0, 0, 0, 1]"},
  };
  for (const auto& [text, message] : cases) {
    write(pair, text);
    auto r = dataset::open_euroc(root.string());
    ASSERT_FALSE(r.ok()) << text;
    EXPECT_NE(r.message().find(message), std::string::npos) << r.message();
  }
  fs::remove(pair);
  write(root / "mav0" / "lidar0" / "sensor.yaml", "sensor_type: lidar\nT_BS:\n  data: [1, 2]\n");
  auto r = dataset::open_euroc(root.string());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("lidar0/sensor.yaml: T_BS.data: expected 16 values"), std::string::npos)
      << r.message();
}

TEST(EurocLidar, SensorYamlCamerasMakeTheBodyTheRigFrame) {
  const fs::path root = folder("lidar_body");
  const M4 kBodyCam0 = pose(-1.2, {1, 1, 0}, {0.02, 0.07, -0.01});
  const M4 kBodyCam1 = pose(0.5, {0, 1, 0}, {0.1, 0.0, 0.0});
  const std::string intr = "resolution: [32, 24]\ncamera_model: pinhole\nintrinsics: [40, 41, 16, 12]\n"
                           "distortion_model: radial-tangential\ndistortion_coefficients: [0, 0, 0, 0]\n";
  write(root / "mav0" / "cam0" / "sensor.yaml", sensor_yaml(kBodyCam0, "camera") + intr);
  write(root / "mav0" / "cam1" / "sensor.yaml", sensor_yaml(kBodyCam1, "camera") + intr);
  write(root / "mav0" / "lidar0" / "sensor.yaml", sensor_yaml(kBodyLidar, "lidar"));
  std::vector<std::string> warnings;
  const auto cal = first_calibration(root, &warnings);
  EXPECT_EQ(cal.rig_frame, "body (EuRoC T_BS)");
  ASSERT_TRUE(cal.rig.lidar.has_value());
  expect_pose(cal.rig.lidar->T_rig_lidar, kBodyLidar, "T_body_lidar");
  expect_pose(cal.rig.cameras.at(1).T_rig_cam, kBodyCam1, "T_body_cam1");

  // No extrinsic anywhere: the scans are delivered in their own frame, with a warning.
  fs::remove(root / "mav0" / "lidar0" / "sensor.yaml");
  warnings.clear();
  const auto none = first_calibration(root, &warnings);
  EXPECT_FALSE(none.rig.lidar.has_value());
  EXPECT_TRUE(any_contains(warnings, "no LiDAR extrinsic")) << ::testing::PrintToString(warnings);

  // A bad camera sensor.yaml names the file and the key.
  write(root / "mav0" / "cam1" / "sensor.yaml",
        sensor_yaml(kBodyCam1, "camera") + "resolution: [32, 24]\nintrinsics: [40, 41, 16]\n"
                                           "distortion_coefficients: [0, 0, 0, 0]\n");
  auto r = dataset::open_euroc(root.string());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("cam1/sensor.yaml: intrinsics: expected 4 values [fu, fv, cu, cv], got 3"),
            std::string::npos)
      << r.message();
}
