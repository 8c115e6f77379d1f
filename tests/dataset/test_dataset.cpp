// Dataset readers: EuRoC/ASL folders (ours and real-EuRoC style), KITTI raw,
// ROS 2 MCAP bags built from the published message definitions; bad input;
// folder -> MCAP -> folder is lossless. Pixels are checked with OpenCV.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include <opencv2/imgcodecs.hpp>

#include "common/dataset/convert.hpp"
#include "common/dataset/dataset.hpp"
#include "common/mcap/writer.hpp"
#include "common/transport/topics.hpp"
#include "tests/dataset/dataset_fixtures.hpp"

using namespace omnislam;
using namespace omnislam::testing;

namespace {

fs::path temp_dir(const std::string& name) {
  return fs::path(::testing::TempDir()) / ("omnislam_dataset_" + name);
}

struct Collected {
  std::vector<dataset::CalibrationEvent> calibrations;
  std::vector<dataset::ImageEvent> images;
  std::vector<dataset::ScanEvent> scans;
  std::vector<dataset::Event> order;
};

Collected collect(dataset::DatasetReader& r) {
  Collected c;
  while (true) {
    auto e = r.next();
    EXPECT_TRUE(e.ok()) << e.message();
    if (!e.ok() || !*e) break;
    c.order.push_back(**e);
    if (auto* x = std::get_if<dataset::CalibrationEvent>(&**e)) c.calibrations.push_back(*x);
    if (auto* x = std::get_if<dataset::ImageEvent>(&**e)) c.images.push_back(*x);
    if (auto* x = std::get_if<dataset::ScanEvent>(&**e)) c.scans.push_back(*x);
  }
  return c;
}

bool has_warning(const dataset::DatasetReader& r, const std::string& a, const std::string& b = "") {
  for (const auto& w : r.warnings())
    if (w.find(a) != std::string::npos && w.find(b) != std::string::npos) return true;
  return false;
}

dataset::DatasetOptions quiet() {
  dataset::DatasetOptions o;
  o.on_warning = [](const std::string&) {};
  return o;
}

}  // namespace

TEST(Euroc, SimulatorFolderGivesCalibrationThenTimeOrderedImagesAndScans) {
  const fs::path root = temp_dir("sim");
  FolderSpec spec;
  spec.colour = true;
  write_euroc_folder(root, spec);
  auto r = dataset::open_dataset(root.string(), quiet());
  ASSERT_TRUE(r.ok()) << r.message();
  const Collected c = collect(**r);
  EXPECT_TRUE((*r)->warnings().empty()) << (*r)->warnings().front();
  ASSERT_EQ(c.calibrations.size(), 1u);
  ASSERT_TRUE(std::holds_alternative<dataset::CalibrationEvent>(c.order.front()));
  const Rig& rig = c.calibrations[0].rig;
  ASSERT_EQ(rig.cameras.size(), 2u);
  EXPECT_TRUE(rig.lidar.has_value());
  EXPECT_NEAR(rig.cameras[1].T_rig_cam.translation().x(), 0.1, 1e-12);
  ASSERT_EQ(c.images.size(), 8u);
  ASSERT_EQ(c.scans.size(), 2u);
  for (std::size_t i = 1; i < c.order.size(); ++i) {
    EXPECT_LE(dataset::event_stamp(c.order[i - 1]), dataset::event_stamp(c.order[i]));
  }
  for (const auto& im : c.images) {
    const int k = static_cast<int>((im.stamp_ns - spec.t0) / spec.frame_dt);
    EXPECT_EQ(im.encoding, "png");
    EXPECT_EQ(im.width, 32u);
    EXPECT_EQ(im.height, 24u);
    // The bytes are the file's; OpenCV decodes them to the pixels we wrote.
    EXPECT_EQ(im.data, file_bytes(im.source));
    cv::Mat decoded = cv::imdecode(im.data, cv::IMREAD_UNCHANGED);
    cv::Mat want = test_image(im.camera_index, k, 32, 24, true);
    ASSERT_EQ(decoded.size(), want.size());
    EXPECT_EQ(cv::norm(decoded, want, cv::NORM_INF), 0.0) << im.source;
  }
  // Same stamp: camera 0 before camera 1.
  EXPECT_EQ(c.images[0].camera_index, 0);
  EXPECT_EQ(c.images[1].camera_index, 1);
  for (int k = 0; k < 2; ++k) {
    const auto& sc = c.scans[k];
    const auto want = test_scan(k, spec.points);
    ASSERT_EQ(sc.num_points(), want.size());
    for (std::size_t i = 0; i < want.size(); ++i) {
      EXPECT_EQ(sc.xyz[3 * i], want[i].x);
      EXPECT_EQ(sc.xyz[3 * i + 2], want[i].z);
      EXPECT_EQ(sc.intensity[i], want[i].intensity);
      EXPECT_EQ(sc.time_offset_ns[i], std::llround(static_cast<double>(want[i].time_s) * 1e9));
    }
  }
  // rewind() starts again with the calibration.
  ASSERT_TRUE((*r)->rewind().ok());
  auto first = (*r)->next();
  ASSERT_TRUE(first.ok() && *first);
  EXPECT_TRUE(std::holds_alternative<dataset::CalibrationEvent>(**first));
}

TEST(Euroc, RealEurocLayoutFallsBackToSensorYaml) {
  const fs::path root = temp_dir("real");
  FolderSpec spec;
  spec.rig_yaml = false;
  spec.scans = 0;
  spec.cameras = 1;
  write_euroc_folder(root, spec);
  // EuRoC's own sensor.yaml (OpenCV-style header included).
  std::ofstream(root / "mav0" / "cam0" / "sensor.yaml") <<
      "%YAML:1.0\n"
      "sensor_type: camera\n"
      "comment: VI-Sensor cam0 (MT9M034)\n"
      "T_BS:\n  cols: 4\n  rows: 4\n"
      "  data: [0.0148655429818, -0.999880929698, 0.00414029679422, -0.0216401454975,\n"
      "         0.999557249008, 0.0149672133247, 0.025715529948, -0.064676986768,\n"
      "        -0.0257744366974, 0.00375618835797, 0.999660727178, 0.00981073058949,\n"
      "         0.0, 0.0, 0.0, 1.0]\n"
      "rate_hz: 20\n"
      "resolution: [32, 24]\n"
      "camera_model: pinhole\n"
      "intrinsics: [458.654, 457.296, 367.215, 248.375] #fu, fv, cu, cv\n"
      "distortion_model: radial-tangential\n"
      "distortion_coefficients: [-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05]\n";
  auto r = dataset::open_euroc(root.string(), quiet());
  ASSERT_TRUE(r.ok()) << r.message();
  const Collected c = collect(**r);
  ASSERT_EQ(c.calibrations.size(), 1u);
  const auto& cam = c.calibrations[0].rig.cameras.at(0);
  const auto p = cam.camera.model().params_vector();
  EXPECT_EQ(cam.camera.model().name(), "pinhole-radtan");
  EXPECT_DOUBLE_EQ(p[0], 458.654);
  EXPECT_DOUBLE_EQ(p[3], 248.375);
  EXPECT_DOUBLE_EQ(p[4], -0.28340811);
  EXPECT_NEAR(cam.T_rig_cam.translation().y(), -0.064676986768, 1e-12);
  EXPECT_NEAR(cam.T_rig_cam.linear()(0, 1), -0.999880929698, 1e-9);
  EXPECT_EQ(c.images.size(), 4u);
  EXPECT_FALSE(c.calibrations[0].rig.lidar.has_value());
}

TEST(Euroc, BadInputIsReportedWithFileAndLineAndTheRestIsDelivered) {
  const fs::path root = temp_dir("bad");
  FolderSpec spec;
  spec.frames = 5;
  write_euroc_folder(root, spec);
  const fs::path cam0 = root / "mav0" / "cam0";
  const TimeNs t0 = spec.t0, dt = spec.frame_dt;
  // A missing image, a repeated stamp, one out of order, a garbage line.
  fs::remove(cam0 / "data" / (std::to_string(t0 + 2 * dt) + ".png"));
  {
    std::ofstream csv(cam0 / "data.csv", std::ios::app);
    csv << t0 + 4 * dt << "," << t0 + 4 * dt << ".png\n";  // line 7: duplicate of line 6
    csv << t0 + dt / 2 << "," << t0 << ".png\n";            // line 8: earlier than line 7
    csv << "not-a-stamp,x.png\n";                            // line 9
  }
  // A wrong-size image for cam1, frame 1.
  cv::imwrite((root / "mav0" / "cam1" / "data" / (std::to_string(t0 + dt) + ".png")).string(),
              test_image(1, 1, 16, 12, false));
  // A scan cut in the middle of a point.
  const fs::path bin = root / "mav0" / "lidar0" / "data" / (std::to_string(t0 + 10'000'000) + ".bin");
  auto bytes = file_bytes(bin);
  std::ofstream(bin, std::ios::binary | std::ios::trunc).write(reinterpret_cast<const char*>(bytes.data()), 20 * 7 + 9);

  auto r = dataset::open_euroc(root.string(), quiet());
  ASSERT_TRUE(r.ok()) << r.message();
  const Collected c = collect(**r);
  const std::string csv = (cam0 / "data.csv").string();
  EXPECT_TRUE(has_warning(**r, csv + ":7", "duplicate timestamp")) << ::testing::PrintToString((*r)->warnings());
  EXPECT_TRUE(has_warning(**r, csv + ":8", "not monotonic"));
  EXPECT_TRUE(has_warning(**r, csv + ":9", "expected '<timestamp ns>,<file name>'"));
  EXPECT_TRUE(has_warning(**r, std::to_string(t0 + 2 * dt) + ".png", "missing"));
  EXPECT_TRUE(has_warning(**r, std::to_string(t0 + dt) + ".png", "16x12 but the calibration of cam1 says 32x24"));
  EXPECT_TRUE(has_warning(**r, bin.string(), "7 complete points are delivered"));
  EXPECT_TRUE(has_warning(**r, bin.string(), "offset 140"));
  // cam0: 5 listed - 1 missing + 1 (out-of-order line, its file exists) = 5; cam1: 5.
  EXPECT_EQ(c.images.size(), 10u);
  ASSERT_EQ(c.scans.size(), 2u);
  EXPECT_EQ(c.scans[0].num_points(), 7u);
  EXPECT_EQ(c.scans[1].num_points(), 50u);
  for (std::size_t i = 1; i < c.order.size(); ++i) {
    EXPECT_LE(dataset::event_stamp(c.order[i - 1]), dataset::event_stamp(c.order[i]));
  }
  // Missing folder: a clear error.
  auto none = dataset::open_dataset((root / "nope").string(), quiet());
  ASSERT_FALSE(none.ok());
  EXPECT_NE(none.message().find("does not exist"), std::string::npos);
}

TEST(Convert, FolderToMcapToFolderKeepsEveryImageAndScanByteForByte) {
  const fs::path src = temp_dir("lossless_src"), dst = temp_dir("lossless_dst");
  const std::string mcap_path = temp_dir("lossless.mcap").string();
  FolderSpec spec;
  spec.cameras = 3;
  spec.colour = true;
  spec.scans = 3;
  spec.points = 500;
  write_euroc_folder(src, spec);
  {
    auto in = dataset::open_dataset(src.string(), quiet());
    ASSERT_TRUE(in.ok()) << in.message();
    auto out = dataset::ContractMcapWriter::open(mcap_path);
    ASSERT_TRUE(out.ok());
    auto st = dataset::dataset_to_mcap(**in, **out);
    ASSERT_TRUE(st.ok()) << st.message();
    EXPECT_EQ(st->images, 12u);
    EXPECT_EQ(st->scans, 3u);
    ASSERT_TRUE((*out)->close().ok());
  }
  fs::remove_all(dst);
  {
    auto in = dataset::open_dataset(mcap_path, quiet());
    ASSERT_TRUE(in.ok()) << in.message();
    auto out = dataset::EurocWriter::create(dst.string());
    ASSERT_TRUE(out.ok());
    auto st = dataset::dataset_to_folder(**in, **out, nullptr);
    ASSERT_TRUE(st.ok()) << st.message();
    EXPECT_TRUE((*in)->warnings().empty()) << (*in)->warnings().front();
  }
  std::size_t compared = 0;
  for (const auto& e : fs::recursive_directory_iterator(src / "mav0")) {
    if (!e.is_regular_file()) continue;
    const fs::path rel = fs::relative(e.path(), src);
    ASSERT_TRUE(fs::exists(dst / rel)) << rel;
    EXPECT_EQ(file_bytes(e.path()), file_bytes(dst / rel)) << rel;
    ++compared;
  }
  EXPECT_EQ(compared, 12u + 3u + 3u + 1u);  // images, scans, camera csvs, lidar csv
  // The calibration survives too.
  auto a = read_rig_yaml((src / "rig.yaml").string());
  auto b = read_rig_yaml((dst / "rig.yaml").string());
  ASSERT_TRUE(a.ok() && b.ok()) << b.message();
  ASSERT_EQ(b->cameras.size(), 3u);
  EXPECT_EQ(a->cameras[2].camera.model().params_vector(), b->cameras[2].camera.model().params_vector());
  EXPECT_TRUE(a->cameras[2].T_rig_cam.isApprox(b->cameras[2].T_rig_cam, 1e-12));
}

TEST(Kitti, RawDriveFolderGivesRectifiedRigStampsAndScans) {
  const fs::path date = temp_dir("kitti");
  fs::remove_all(date);
  const fs::path drive = date / "2011_09_26_drive_0001_sync";
  std::ofstream(fs::path((fs::create_directories(drive), date / "calib_cam_to_cam.txt"))) <<
      "calib_time: 09-Jan-2012 13:57:47\ncorner_dist: 9.950000e-02\n"
      "S_rect_00: 1.242000e+03 3.750000e+02\n"
      "R_rect_00: 9.999239e-01 9.837760e-03 -7.445048e-03 -9.869795e-03 9.999421e-01 -4.278459e-03 7.402527e-03 4.351614e-03 9.999631e-01\n"
      "P_rect_00: 7.215377e+02 0.000000e+00 6.095593e+02 0.000000e+00 0.000000e+00 7.215377e+02 1.728540e+02 0.000000e+00 0.000000e+00 0.000000e+00 1.000000e+00 0.000000e+00\n"
      "S_rect_01: 1.242000e+03 3.750000e+02\n"
      "P_rect_01: 7.215377e+02 0.000000e+00 6.095593e+02 -3.875744e+02 0.000000e+00 7.215377e+02 1.728540e+02 0.000000e+00 0.000000e+00 0.000000e+00 1.000000e+00 0.000000e+00\n";
  std::ofstream(date / "calib_velo_to_cam.txt") <<
      "calib_time: 15-Mar-2012 11:37:16\n"
      "R: 7.533745e-03 -9.999714e-01 -6.166020e-04 1.480249e-02 7.280733e-04 -9.998902e-01 9.998621e-01 7.523790e-03 1.480755e-02\n"
      "T: -4.069766e-03 -7.631618e-02 -2.717806e-01\n";
  for (int i = 0; i < 2; ++i) {
    const fs::path d = drive / ("image_0" + std::to_string(i));
    fs::create_directories(d / "data");
    std::ofstream ts(d / "timestamps.txt");
    for (int k = 0; k < 2; ++k) {
      ts << "2011-09-26 13:02:25." << (k == 0 ? "964389445" : "068847508") << "\n";
      cv::imwrite((d / "data" / ("000000000" + std::to_string(k) + ".png")).string(),
                  test_image(i, k, 1242, 375, false));
    }
  }
  // The second line is earlier than the first in the folder above on purpose:
  // KITTI stamps are parsed as written; second 25.068 < 25.964 is reported.
  const fs::path v = drive / "velodyne_points";
  fs::create_directories(v / "data");
  std::ofstream(v / "timestamps_start.txt") << "2011-09-26 13:02:25.912494817\n";
  std::ofstream(v / "timestamps.txt") << "2011-09-26 13:02:25.951199337\n";
  std::vector<float> pts = {1, 2, 3, 0.5f, 4, 5, 6, 0.25f};
  std::ofstream(v / "data" / "0000000000.bin", std::ios::binary)
      .write(reinterpret_cast<const char*>(pts.data()), pts.size() * 4);

  auto r = dataset::open_dataset(drive.string(), quiet());
  ASSERT_TRUE(r.ok()) << r.message();
  const Collected c = collect(**r);
  ASSERT_EQ(c.calibrations.size(), 1u);
  const Rig& rig = c.calibrations[0].rig;
  ASSERT_EQ(rig.cameras.size(), 2u);
  // Baseline of the rectified stereo pair: 387.5744 / 721.5377 = 0.5371 m.
  EXPECT_NEAR(rig.cameras[1].T_rig_cam.translation().x(), 387.5744 / 721.5377, 1e-9);
  ASSERT_TRUE(rig.lidar.has_value());
  // R_rect_00 * [R|T] applied to the LiDAR origin = R_rect_00 * T.
  EXPECT_NEAR(rig.lidar->T_rig_lidar.translation().z(),
              7.402527e-03 * -4.069766e-03 + 4.351614e-03 * -7.631618e-02 + 9.999631e-01 * -2.717806e-01, 1e-9);
  // 2011-09-26 13:02:25 UTC = 1317042145 s (date -u -d '2011-09-26 13:02:25' +%s).
  ASSERT_EQ(c.scans.size(), 1u);
  EXPECT_EQ(c.scans[0].stamp_ns, 1317042145'912494817ll);
  EXPECT_EQ(c.scans[0].xyz, (std::vector<float>{1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(c.scans[0].intensity, (std::vector<float>{0.5f, 0.25f}));
  EXPECT_TRUE(c.scans[0].time_offset_ns.empty());
  ASSERT_EQ(c.images.size(), 4u);
  EXPECT_EQ(c.images[0].stamp_ns, 1317042145'068847508ll);
  EXPECT_EQ(c.images[3].stamp_ns, 1317042145'964389445ll);
  EXPECT_TRUE(has_warning(**r, "image_00/timestamps.txt:2", "not monotonic"))
      << ::testing::PrintToString((*r)->warnings());
}

// KITTI raw ground truth (oxts/): the devkit's conversion, checked against
// numbers computed by hand (python, the devkit's formulas written out): a
// 0.0001 deg step of longitude at 49 deg N is 7.303216 m east, of latitude
// 11.131960 m north; R = Rz(yaw) Ry(pitch) Rx(roll).
TEST(Kitti, OxtsGroundTruthIsTheDevkitPoseCarriedToTheRectifiedCam0) {
  const fs::path date = temp_dir("kitti_oxts");
  fs::remove_all(date);
  const fs::path drive = date / "2011_09_26_drive_0002_sync";
  fs::create_directories(drive / "oxts" / "data");
  fs::create_directories(drive / "velodyne_points");
  std::ofstream(date / "calib_cam_to_cam.txt") <<
      "S_rect_00: 1.242000e+03 3.750000e+02\n"
      "R_rect_00: 9.999239e-01 9.837760e-03 -7.445048e-03 -9.869795e-03 9.999421e-01 -4.278459e-03 7.402527e-03 4.351614e-03 9.999631e-01\n"
      "P_rect_00: 7.215377e+02 0.000000e+00 6.095593e+02 0.000000e+00 0.000000e+00 7.215377e+02 1.728540e+02 0.000000e+00 0.000000e+00 0.000000e+00 1.000000e+00 0.000000e+00\n";
  std::ofstream(date / "calib_velo_to_cam.txt") <<
      "R: 7.533745e-03 -9.999714e-01 -6.166020e-04 1.480249e-02 7.280733e-04 -9.998902e-01 9.998621e-01 7.523790e-03 1.480755e-02\n"
      "T: -4.069766e-03 -7.631618e-02 -2.717806e-01\n";
  std::ofstream(date / "calib_imu_to_velo.txt") <<
      "R: 9.999976e-01 7.553071e-04 -2.035826e-03 -7.854027e-04 9.998898e-01 -1.482298e-02 2.024406e-03 1.482454e-02 9.998881e-01\n"
      "T: -8.086759e-01 3.195559e-01 -7.997231e-01\n";
  auto oxts = [&](int k, const std::string& first_six) {
    char name[32];
    std::snprintf(name, sizeof name, "%010d.txt", k);
    std::ofstream f(drive / "oxts" / "data" / name);
    f << first_six;
    for (int i = 6; i < 30; ++i) f << " 0";
    f << "\n";
  };
  oxts(0, "49.0 8.4 110.0 0 0 0");
  oxts(1, "49.0 8.4001 110.5 0 0 0.1");
  oxts(2, "49.0001 8.4 110.0 0.05 -0.02 0.3");
  {
    std::ofstream(drive / "oxts" / "data" / "0000000003.txt") << "49.0 8.4 nan\n";  // bad: skipped
  }
  // 0000000004.txt is missing: skipped.
  std::ofstream(drive / "oxts" / "timestamps.txt") << "2011-09-26 13:02:25.000000000\n"
                                                    << "2011-09-26 13:02:25.100000000\n"
                                                    << "2011-09-26 13:02:25.200000000\n"
                                                    << "2011-09-26 13:02:25.300000000\n"
                                                    << "2011-09-26 13:02:25.400000000\n";
  auto gt = dataset::read_kitti_oxts(drive.string());
  ASSERT_TRUE(gt.ok()) << gt.message();
  ASSERT_EQ(gt->poses.size(), 3u) << ::testing::PrintToString(gt->warnings);
  EXPECT_EQ(gt->poses[0].stamp_ns, 1317042145'000000000ll);
  EXPECT_EQ(gt->poses[2].stamp_ns, 1317042145'200000000ll);
  ASSERT_EQ(gt->warnings.size(), 2u);
  EXPECT_NE(gt->warnings[0].find("0000000003.txt: expected lat lon alt"), std::string::npos) << gt->warnings[0];
  EXPECT_NE(gt->warnings[1].find("0000000004.txt: missing"), std::string::npos) << gt->warnings[1];

  // (Rotations to 1e-6: the calibration's 7-digit matrices are orthonormalised
  // when read.) World = the first IMU frame, so pose 0 is T_imu_rig; the rig <- imu chain
  // is the LiDAR extrinsic open_kitti reads (R_rect_00 [R|T]) times imu_to_velo.
  // (open_kitti needs an image folder for the rig; the LiDAR pose alone is enough here.)
  fs::create_directories(drive / "image_00" / "data");
  std::ofstream(drive / "image_00" / "timestamps.txt");
  auto reader = dataset::open_kitti(drive.string(), quiet());
  ASSERT_TRUE(reader.ok()) << reader.message();
  auto first = (*reader)->next();
  ASSERT_TRUE(first.ok() && *first) << first.message();
  const auto& cal = std::get<dataset::CalibrationEvent>(**first);
  ASSERT_TRUE(cal.rig.lidar.has_value());
  Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
  M.topLeftCorner<3, 3>() << 9.999976e-01, 7.553071e-04, -2.035826e-03, -7.854027e-04, 9.998898e-01, -1.482298e-02,
      2.024406e-03, 1.482454e-02, 9.998881e-01;
  M.topRightCorner<3, 1>() << -8.086759e-01, 3.195559e-01, -7.997231e-01;
  const Eigen::Isometry3d T_velo_imu(M);
  const Eigen::Isometry3d T_imu_rig = (cal.rig.lidar->T_rig_lidar * T_velo_imu).inverse();
  EXPECT_TRUE(gt->poses[0].T_world_rig.isApprox(T_imu_rig, 1e-6)) << gt->poses[0].T_world_rig.matrix();

  // T_world_imu_k = T_world_rig_k * T_imu_rig^-1: the hand-computed IMU poses.
  const Eigen::Isometry3d imu1 = gt->poses[1].T_world_rig * T_imu_rig.inverse();
  EXPECT_NEAR((imu1.translation() - Eigen::Vector3d(7.303216, 0, 0.5)).norm(), 0, 1e-5) << imu1.translation();
  EXPECT_TRUE(imu1.linear().isApprox(Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitZ()).toRotationMatrix(), 1e-6));
  const Eigen::Isometry3d imu2 = gt->poses[2].T_world_rig * T_imu_rig.inverse();
  EXPECT_NEAR((imu2.translation() - Eigen::Vector3d(0, 11.131960, 0)).norm(), 0, 1e-5) << imu2.translation();
  Eigen::Matrix3d R2;
  R2 << 0.955145428, -0.296105758, -0.004311725, 0.295461105, 0.953847190, -0.053649548, 0.019998667, 0.049969174,
      0.998550517;
  EXPECT_LT((imu2.linear() - R2).cwiseAbs().maxCoeff(), 1e-6) << imu2.linear();

  // Errors name the file: no imu_to_velo calibration, no timestamps.
  fs::remove(date / "calib_imu_to_velo.txt");
  auto no_calib = dataset::read_kitti_oxts(drive.string());
  ASSERT_FALSE(no_calib.ok());
  EXPECT_NE(no_calib.message().find("calib_imu_to_velo.txt: missing or unreadable"), std::string::npos)
      << no_calib.message();
  fs::remove_all(drive / "oxts");
  std::ofstream(date / "calib_imu_to_velo.txt") << "R: 1 0 0 0 1 0 0 0 1\nT: 0 0 0\n";
  auto no_oxts = dataset::read_kitti_oxts(drive.string());
  ASSERT_FALSE(no_oxts.ok());
  EXPECT_NE(no_oxts.message().find("oxts/timestamps.txt: missing or unreadable"), std::string::npos)
      << no_oxts.message();
  fs::remove_all(date);
}
