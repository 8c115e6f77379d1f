// Rig files: Kalibr camchains (the Theta S files and a 3-camera chain), our
// rig YAML, CamOdoCal Mei files, and one error per kind of malformed input.
#include <filesystem>
#include <fstream>
#include <string>

#include <unistd.h>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "common/camera/rig_io.hpp"
#include "tests/camera/camera_test_util.hpp"

namespace omnislam {
namespace {

std::string calib(const std::string& f) { return test::test_data("theta_s/calibration/" + f); }

std::string temp_file(const std::string& name, const std::string& text) {
  const auto dir = std::filesystem::temp_directory_path() / ("omnislam_test_camera_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string path = (dir / name).string();
  std::ofstream(path) << text;
  return path;
}

void expect_params(const Camera& c, const std::string& model, const std::vector<double>& p) {
  EXPECT_EQ(c.model().name(), model);
  const std::vector<double> got = c.model().params_vector();
  ASSERT_EQ(got.size(), p.size());
  for (size_t i = 0; i < p.size(); ++i) EXPECT_DOUBLE_EQ(got[i], p[i]) << model << " " << i;
}

TEST(KalibrIO, ReadsThetaSFilesWithKalibrParameterOrder) {
  OMNISLAM_NEEDS_TEST_DATA();
  auto ds = read_kalibr_camchain(calib("kalibr_ds-none_front.yaml"));
  ASSERT_TRUE(ds) << ds.message();
  ASSERT_EQ(ds->cameras.size(), 1u);
  EXPECT_EQ(ds->cameras[0].name, "cam0");
  EXPECT_EQ(ds->cameras[0].camera.width(), 640);
  EXPECT_TRUE(ds->cameras[0].T_rig_cam.isApprox(Eigen::Isometry3d::Identity()));
  // Kalibr [xi, alpha, fu, fv, pu, pv] -> ours [fx, fy, cx, cy, xi, alpha]
  expect_params(ds->cameras[0].camera, "double-sphere",
                {155.87017636931415, 154.43961091210565, 320.3041386770128, 318.16556297388814,
                 -0.1886089686705862, 0.6051337642526069});
  auto eucm = read_kalibr_camchain(calib("kalibr_eucm-none_back.yaml"));
  ASSERT_TRUE(eucm) << eucm.message();
  expect_params(eucm->cameras[0].camera, "eucm",
                {191.602720519839, 190.28805932804713, 315.51200871093414, 320.33334623175034,
                 0.6370428419592484, 1.085612328815475});
  auto omni = read_kalibr_camchain(calib("kalibr_omni-radtan_front.yaml"));
  ASSERT_TRUE(omni) << omni.message();
  expect_params(omni->cameras[0].camera, "mei",
                {574.8559599939499, 569.9648439685723, 319.0689016323989, 318.55617243717205,
                 1.9906770610651219, -0.08352143092671274, 0.25456190135366186,
                 -0.0009703471692738493, 0.0033193268301606868});
  for (const char* f : {"kalibr_ds-none_back.yaml", "kalibr_eucm-none_front.yaml",
                        "kalibr_omni-radtan_back.yaml", "kalibr_smallboard_ds-none_front.yaml",
                        "kalibr_smallboard_ds-none_back.yaml"}) {
    EXPECT_TRUE(read_kalibr_camchain(calib(f))) << f;
  }
}

TEST(KalibrIO, ReadsCamOdoCalMei) {
  OMNISLAM_NEEDS_TEST_DATA();
  auto c = read_camodocal_yaml(calib("camodocal_mei_front.yaml"));
  ASSERT_TRUE(c) << c.message();
  EXPECT_EQ(c->name, "front");
  expect_params(c->camera, "mei",
                {4.3860460592340058e+02, 4.3509780856262535e+02, 3.2167802015679126e+02,
                 3.2103570310286625e+02, 1.3052872988655382e+00, -2.5586514365318863e-01,
                 1.1696820091164928e-02, -1.4615248826809930e-03, -5.7953653954989279e-04});
  EXPECT_TRUE(read_camodocal_yaml(calib("camodocal_mei_back.yaml")));
}

// A 3-camera chain; T_cn_cnm1 maps p_cnm1 -> p_cn.
const char* kChain = R"(cam0:
  camera_model: pinhole
  distortion_model: radtan
  intrinsics: [458.654, 457.296, 367.215, 248.375]
  distortion_coeffs: [-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05]
  resolution: [752, 480]
cam1:
  T_cn_cnm1:
  - [0.0, -1.0, 0.0, 0.1]
  - [1.0, 0.0, 0.0, 0.0]
  - [0.0, 0.0, 1.0, 0.0]
  - [0.0, 0.0, 0.0, 1.0]
  camera_model: pinhole
  distortion_model: equidistant
  intrinsics: [380.0, 381.0, 510.0, 514.0]
  distortion_coeffs: [0.01, 0.019, -0.0085, 0.0012]
  resolution: [1024, 1024]
cam2:
  T_cn_cnm1:
  - [1.0, 0.0, 0.0, 0.0]
  - [0.0, 1.0, 0.0, 0.0]
  - [0.0, 0.0, 1.0, -0.2]
  - [0.0, 0.0, 0.0, 1.0]
  camera_model: ds
  distortion_model: none
  intrinsics: [-0.19, 0.6, 155.0, 154.0, 320.0, 318.0]
  distortion_coeffs: []
  resolution: [640, 640]
)";

TEST(KalibrIO, ChainsRelativePosesFromCam0) {
  auto rig = parse_kalibr_camchain(kChain, "chain.yaml");
  ASSERT_TRUE(rig) << rig.message();
  ASSERT_EQ(rig->cameras.size(), 3u);
  EXPECT_EQ(rig->cameras[0].camera.model().name(), "pinhole-radtan");
  EXPECT_EQ(rig->cameras[1].camera.model().name(), "kannala-brandt");
  EXPECT_EQ(rig->cameras[2].camera.model().name(), "double-sphere");
  // A point 1 m in front of cam0 seen from cam1: p_c1 = T_c1_c0 p_c0, by hand.
  const Eigen::Vector3d p_rig(0.3, 0.2, 1.0);
  const Eigen::Vector3d p_c1 = rig->cameras[1].T_rig_cam.inverse() * p_rig;
  EXPECT_TRUE(p_c1.isApprox(Eigen::Vector3d(-0.2 + 0.1, 0.3, 1.0), 1e-12)) << p_c1.transpose();
  const Eigen::Vector3d p_c2 = rig->cameras[2].T_rig_cam.inverse() * p_rig;
  EXPECT_TRUE(p_c2.isApprox(Eigen::Vector3d(-0.1, 0.3, 0.8), 1e-12)) << p_c2.transpose();
  // Another rig frame for cam0.
  KalibrReadOptions opt;
  opt.T_rig_cam0.translation() = Eigen::Vector3d(1, 2, 3);
  auto moved = parse_kalibr_camchain(kChain, "chain.yaml", opt);
  ASSERT_TRUE(moved);
  EXPECT_TRUE(moved->cameras[2].T_rig_cam.translation().isApprox(
      rig->cameras[2].T_rig_cam.translation() + Eigen::Vector3d(1, 2, 3)));
}

TEST(KalibrIO, WriteReadRoundTrip) {
  auto rig = parse_kalibr_camchain(kChain, "chain.yaml");
  ASSERT_TRUE(rig);
  const std::string path = temp_file("roundtrip_camchain.yaml", "");
  ASSERT_TRUE(write_kalibr_camchain(*rig, path));
  auto again = read_kalibr_camchain(path);
  ASSERT_TRUE(again) << again.message();
  ASSERT_EQ(again->cameras.size(), 3u);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(again->cameras[i].camera.model().params_vector(),
              rig->cameras[i].camera.model().params_vector());
    EXPECT_TRUE(again->cameras[i].T_rig_cam.isApprox(rig->cameras[i].T_rig_cam, 1e-14));
  }
  // Equisolid has no Kalibr form.
  Rig eq;
  eq.cameras.push_back(
      {"fisheye", Camera(Equisolid<double>::make_default(), 640, 640), Eigen::Isometry3d::Identity()});
  auto text = format_kalibr_camchain(eq);
  ASSERT_FALSE(text);
  EXPECT_NE(text.message().find("no Kalibr equivalent"), std::string::npos);
}

TEST(RigYaml, WriteReadRoundTripWithEquisolidAndLidar) {
  Rig rig;
  ValidArea area;
  area.max_angle_rad = 95.0 * M_PI / 180.0;
  area.circle_cx = 320.5;
  area.circle_cy = 319.5;
  area.circle_radius = 300.0;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitY()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(0, 0, -0.02);
  rig.cameras.push_back({"front", Camera(Equisolid<double>::make_default(), 640, 640, area),
                         Eigen::Isometry3d::Identity()});
  rig.cameras.push_back({"back", Camera(Mei<double>::make_default(), 640, 640), T});
  Eigen::Isometry3d T_lidar = Eigen::Isometry3d::Identity();
  T_lidar.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  T_lidar.translation() = Eigen::Vector3d(0.1, -0.05, 0.3);
  rig.lidar = RigLidar{"top", T_lidar};
  const std::string path = temp_file("rig.yaml", "");
  ASSERT_TRUE(write_rig_yaml(rig, path));
  auto again = read_rig_yaml(path);
  ASSERT_TRUE(again) << again.message();
  ASSERT_EQ(again->cameras.size(), 2u);
  EXPECT_EQ(again->cameras[0].name, "front");
  EXPECT_EQ(again->cameras[0].camera.model().name(), "equisolid");
  EXPECT_EQ(again->cameras[0].camera.model().params_vector(),
            rig.cameras[0].camera.model().params_vector());
  EXPECT_NEAR(again->cameras[0].camera.valid_area().max_angle_rad, area.max_angle_rad, 1e-15);
  EXPECT_EQ(again->cameras[0].camera.valid_area().circle_radius, 300.0);
  EXPECT_TRUE(again->cameras[1].T_rig_cam.isApprox(T, 1e-15));
  ASSERT_TRUE(again->lidar.has_value());
  EXPECT_EQ(again->lidar->name, "top");
  EXPECT_TRUE(again->lidar->T_rig_lidar.isApprox(T_lidar, 1e-15));
}

// ---- malformed files: one error per kind, naming the file, key and reason.

struct BadCase {
  const char* name;
  std::string from, to;  // text substitution applied to kChain
  std::string expect_key, expect_reason;
};

std::string replaced(std::string s, const std::string& from, const std::string& to) {
  const size_t at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return s.replace(at, from.size(), to);
}

TEST(KalibrIO, EachMalformedFileGetsItsOwnError) {
  const BadCase cases[] = {
      {"missing_key", "  intrinsics: [380.0, 381.0, 510.0, 514.0]\n", "", "cam1.intrinsics",
       "missing key"},
      {"wrong_count", "[380.0, 381.0, 510.0, 514.0]", "[380.0, 381.0, 510.0]", "cam1.intrinsics",
       "expected 4 values"},
      {"wrong_dist_count", "[0.01, 0.019, -0.0085, 0.0012]", "[0.01, 0.019]",
       "cam1.distortion_coeffs", "expected 4 values"},
      {"non_finite", "155.0, 154.0", ".nan, 154.0", "cam2.intrinsics[2]", "non-finite"},
      {"not_a_number", "155.0, 154.0", "abc, 154.0", "cam2.intrinsics[2]", "not a number"},
      {"non_orthonormal", "[0.0, -1.0, 0.0, 0.1]", "[0.0, -1.2, 0.0, 0.1]", "cam1.T_cn_cnm1",
       "not orthonormal"},
      {"reflection", "[0.0, 0.0, 1.0, -0.2]", "[0.0, 0.0, -1.0, -0.2]", "cam2.T_cn_cnm1",
       "not orthonormal"},
      {"bad_last_row", "  - [0.0, 0.0, 1.0, -0.2]\n  - [0.0, 0.0, 0.0, 1.0]",
       "  - [0.0, 0.0, 1.0, -0.2]\n  - [0.0, 0.0, 0.5, 1.0]", "cam2.T_cn_cnm1", "last row"},
      {"short_row", "[0.0, 0.0, 1.0, -0.2]", "[0.0, 0.0, 1.0]", "cam2.T_cn_cnm1[2]",
       "expected 4 values"},
      {"unknown_model", "camera_model: ds", "camera_model: fov", "cam2.camera_model",
       "unsupported camera_model 'fov'"},
      {"bad_combination", "camera_model: ds\n  distortion_model: none",
       "camera_model: ds\n  distortion_model: radtan", "cam2.distortion_model",
       "unsupported distortion_model 'radtan'"},
      {"bad_resolution", "[640, 640]", "[640]", "cam2.resolution", "expected 2 values"},
      {"bad_value", "155.0, 154.0", "-155.0, 154.0", "cam2.intrinsics", "must be > 0"},
      {"syntax", "cam2:", "cam2: [", "", "YAML syntax error"},
  };
  for (const BadCase& c : cases) {
    const std::string path = temp_file(std::string(c.name) + ".yaml", replaced(kChain, c.from, c.to));
    auto rig = read_kalibr_camchain(path);
    ASSERT_FALSE(rig) << c.name;
    const std::string msg = rig.message();
    EXPECT_EQ(msg.rfind(path + ": ", 0), 0u) << c.name << ": " << msg;
    EXPECT_NE(msg.find(c.expect_key), std::string::npos) << c.name << ": " << msg;
    EXPECT_NE(msg.find(c.expect_reason), std::string::npos) << c.name << ": " << msg;
  }
  auto missing = read_kalibr_camchain("/nonexistent/camchain.yaml");
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.message().find("/nonexistent/camchain.yaml: cannot open"), std::string::npos);
  auto empty = parse_kalibr_camchain("foo: 1\n", "empty.yaml");
  ASSERT_FALSE(empty);
  EXPECT_NE(empty.message().find("empty.yaml: cam0: missing key"), std::string::npos);
}

TEST(RigYaml, EachMalformedFileGetsItsOwnError) {
  Rig rig;
  rig.cameras.push_back(
      {"front", Camera(Equisolid<double>::make_default(), 640, 640), Eigen::Isometry3d::Identity()});
  rig.cameras.push_back(
      {"back", Camera(Equisolid<double>::make_default(), 640, 640), Eigen::Isometry3d::Identity()});
  rig.lidar = RigLidar{"top", Eigen::Isometry3d::Identity()};
  const std::string good = format_rig_yaml(rig);
  ASSERT_TRUE(parse_rig_yaml(good, "rig.yaml")) << good;
  struct Case {
    std::string from, to, key, reason;
  };
  const Case cases[] = {
      {"omnislam_rig_version: 1", "omnislam_rig_version: 7", "omnislam_rig_version", "unsupported version"},
      {"omnislam_rig_version: 1\n", "", "omnislam_rig_version", "missing key"},
      {"model: equisolid", "model: fisheye624", "cameras[0].params", "unknown camera model"},
      {"params: [165, ", "params: [", "cameras[0].params", "expects 10 parameters"},
      {"params: [165, ", "params: [.inf, ", "cameras[0].params[0]", "non-finite"},
      {"name: top\n", "", "lidar.name", "missing key"},
      {"resolution: [640, 640]", "resolution: [640, 0]", "cameras[0].resolution", "positive integers"},
      {"name: back", "name: front", "cameras[1].name", "duplicate camera name 'front'"},
      {"      - [0, 0, 0, 1]\n  - name: back", "      - [0, 0, 0.5, 1]\n  - name: back",
       "cameras[0].T_rig_cam", "last row"},
  };
  for (const Case& c : cases) {
    const size_t at = good.find(c.from);
    ASSERT_NE(at, std::string::npos) << c.from << "\n" << good;
    std::string text = good;
    text.replace(at, c.from.size(), c.to);
    auto r = parse_rig_yaml(text, "rig.yaml");
    ASSERT_FALSE(r) << c.from;
    EXPECT_NE(r.message().find("rig.yaml: " + c.key), std::string::npos) << r.message();
    EXPECT_NE(r.message().find(c.reason), std::string::npos) << r.message();
  }
}

}  // namespace
}  // namespace omnislam
