// Regression tests for what fuzzing found (tests/fuzz, docs/robustness.md
// "Fuzzing"): each input below made a reader crash (an uncaught yaml-cpp
// exception: std::terminate) or run into undefined behaviour before its fix.
// The same inputs are kept in the fuzz corpora (tests/fuzz/corpus/<target>/crash-*).
// Each test asserts the reader returns an error that names the input and
// the problem, or (KITTI time stamps) skips the line with a warning.
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <unistd.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "common/camera/rig_io.hpp"
#include "common/image/decode_gray.hpp"
#include "common/dataset/dataset.hpp"
#include "common/transport/config.hpp"
#include "common/transport/qos.hpp"
#include "fusion/budget/budget_config.hpp"
#include "fusion/depth/depth_config.hpp"
#include "fusion/tracking/tracker_config.hpp"
#include "tools/launch/launch_file.hpp"

using namespace omnislam;
namespace fs = std::filesystem;

namespace {

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("omnislam-fuzz-regress-" + name + "-" + std::to_string(getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}
void write(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << text;
}
// The error, or a marker when the reader succeeded.
template <class R>
std::string error_of(const R& r) {
  return r ? std::string("<no error>") : r.message();
}

}  // namespace

// fuzz_kalibr_yaml crash-a26f71b265d8: `cam0:` holding a scalar; the reader
// looked up cam0.T_cam_imu in it (yaml-cpp throws on operator[] of a scalar).
TEST(FuzzRegression, KalibrCameraThatIsAScalar) {
  const auto r = parse_kalibr_camchain("cam0:\n  camera_mocam cam\n", "camchain.yaml");
  EXPECT_EQ(error_of(r), "camchain.yaml: cam0: expected a map");
}

// The same kind deeper: a camera's key under it a scalar where a map is expected.
TEST(FuzzRegression, KalibrDeeperScalarIsAnErrorNamingTheFile) {
  const auto r = parse_kalibr_camchain("cam0:\n  camera_model: pinhole\n  intrinsics: 5\n  resolution: [640, 480]\n"
                                       "  distortion_model: radtan\n  distortion_coeffs: [0, 0, 0, 0]\n"
                                       "cam1: 3\n", "camchain.yaml");
  ASSERT_FALSE(r);
  EXPECT_NE(r.message().find("camchain.yaml: "), std::string::npos) << r.message();
}

// fuzz_camodocal_yaml crash-bda80cd9624f: `mirror_parameters: "xi:YA2;"` (a
// scalar); the reader looked up mirror_parameters.xi in it.
TEST(FuzzRegression, CamOdoCalSectionThatIsAScalar) {
  const std::string text =
      "model_type: MEI\ncamera_name: camera\nimage_width: 640\nimage_height: 480\n"
      "mirror_parameters:\n   xi:YA2;\n"
      "distortion_parameters:\n   k1: -0.2\n   k2: 0.05\n   p1: 0.0001\n   p2: -0.0002\n"
      "projection_parameters:\n   gamma1: 700.0\n   gamma2: 700.0\n   u0: 320.0\n   v0: 240.0\n";
  const auto r = parse_camodocal_yaml(text, "cam.yaml");
  EXPECT_EQ(error_of(r), "cam.yaml: mirror_parameters: expected a map (with key xi)");
}

// fuzz_config_yaml crash-d362c42532af: a transport file whose document is a
// scalar (`tr#a` after the comments); the reader looked up `transport` in it.
TEST(FuzzRegression, TransportConfigThatIsAScalar) {
  const fs::path d = temp_dir("transport");
  write(d / "t.yaml", "# Transport: a comment\ntr#a\n");
  const auto r = transport::TransportConfig::from_yaml_file((d / "t.yaml").string());
  EXPECT_EQ(error_of(r), (d / "t.yaml").string() + ": expected a YAML map (with a 'transport:' section)");
  // An empty file is still the defaults.
  write(d / "empty.yaml", "");
  EXPECT_TRUE(transport::TransportConfig::from_yaml_file((d / "empty.yaml").string()));
  fs::remove_all(d);
}

// fuzz_qos_yaml crash-e02b623024e1 (a document that is a scalar) and
// crash-non-scalar-profile-name (a profile named by a list: `? [x]`).
TEST(FuzzRegression, QosProfilesThatAreAScalarOrNamedByAList) {
  const fs::path d = temp_dir("qos");
  write(d / "scalar.yaml", "# QoS profiles\nKeys\n");
  EXPECT_EQ(error_of(transport::QosLibrary::from_yaml_file((d / "scalar.yaml").string())),
            (d / "scalar.yaml").string() + ": missing map 'profiles' (the file is not a YAML map)");
  write(d / "key.yaml", "profiles:\n  ? [x]\n  : {depth: 3}\n");
  const std::string e = error_of(transport::QosLibrary::from_yaml_file((d / "key.yaml").string()));
  EXPECT_EQ(e.rfind((d / "key.yaml").string() + ": unexpected YAML structure: ", 0), 0u) << e;
  fs::remove_all(d);
}

// fuzz_config_yaml crash-tracker-non-scalar-key: a key of `tracker:` that is
// a list (`? [a, b]`): yaml_section (tracker, budget) read it as a string.
TEST(FuzzRegression, ConfigSectionKeyThatIsAList) {
  const std::string tracker = "tracker:\n  ? [a, b]\n  : 3\n", budget = "budget:\n  ? [a, b]\n  : 3\n";
  const std::string e1 = error_of(tracking::TrackerConfig::from_yaml(tracker, "pipeline.yaml"));
  const std::string e2 = error_of(budget::BudgetConfig::from_yaml(budget, "pipeline.yaml"));
  EXPECT_EQ(e1.rfind("pipeline.yaml: unexpected YAML structure: ", 0), 0u) << e1;
  EXPECT_EQ(e2.rfind("pipeline.yaml: unexpected YAML structure: ", 0), 0u) << e2;
  // A good section still reads.
  EXPECT_TRUE(tracking::TrackerConfig::from_yaml("tracker:\n  fast_threshold: 25\n", "pipeline.yaml"));
}

// fuzz_config_yaml crash-depth-scalar-document / crash-depth-non-scalar-key.
TEST(FuzzRegression, DepthConfigScalarDocumentOrListKey) {
  EXPECT_EQ(error_of(depth::parse_depth_config("just a scalar\n", "depth.yaml")),
            "depth.yaml: expected a YAML map (with a 'depth:' section)");
  EXPECT_TRUE(depth::parse_depth_config("", "depth.yaml"));  // an empty file: the defaults
  const std::string e = error_of(depth::parse_depth_config("depth:\n  ? {a: 1}\n  : 3\n", "depth.yaml"));
  EXPECT_EQ(e.rfind("depth.yaml: unexpected YAML structure: ", 0), 0u) << e;
}

// The launch reader's guard: services holding a map of lists of maps where
// strings are expected is an error naming the file, not an exception.
TEST(FuzzRegression, LaunchFileWithUnexpectedStructureIsAnError) {
  launch::LaunchContext context;
  context.num_cameras = 2;
  for (const char* text : {"services:\n  - name: [a]\n    exec: x\n", "services:\n  - ? [a]\n    : b\n",
                           "vars:\n  ? [a]\n  : b\nservices: []\n"}) {
    const auto r = launch::parse_launch_yaml(text, "l.yaml", context);
    ASSERT_FALSE(r) << text;
    EXPECT_EQ(r.message().rfind("l.yaml: ", 0), 0u) << r.message();
  }
}

// fuzz_kitti_dataset crash-ce2656aaebb3: a time stamp of year 20119 made
// the conversion to ns overflow int64 (undefined behaviour; the scan got a
// garbage stamp). Now the line is skipped with a warning naming it.
TEST(FuzzRegression, KittiTimestampOutsideInt64NsIsSkippedWithAWarning) {
  const fs::path d = temp_dir("kitti");
  write(d / "calib_cam_to_cam.txt", "R_rect_00: 1 0 0 0 1 0 0 0 1\nP_rect_00: 700 0 600 0 0 700 170 0 0 0 1 0\n"
                                     "S_rect_00: 1242 375\n");
  write(d / "image_00" / "timestamps.txt", "20119-0-26 13:02:25.964388445\n2011-09-26 13:02:26.067700000\n"
                                           "2011-13-26 13:02:26.167700000\n");
  // The good line (index 1) has its image: a PNG header claiming 1242x375.
  const unsigned char png[] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n', 0, 0, 0, 13, 'I', 'H', 'D', 'R',
                               0, 0, 0x04, 0xda, 0, 0, 0x01, 0x77, 8, 0, 0, 0, 0, 0, 0, 0, 0};
  write(d / "image_00" / "data" / "0000000001.png", std::string(reinterpret_cast<const char*>(png), sizeof png));
  const auto reader = dataset::open_kitti(d.string());
  ASSERT_TRUE(reader) << reader.message();
  const auto& w = (*reader)->warnings();
  int skipped = 0;
  for (const auto& s : w) {
    if (s.find("cannot read a date-time") != std::string::npos) {
      ++skipped;
      EXPECT_TRUE(s.find("timestamps.txt:1") != std::string::npos || s.find("timestamps.txt:3") != std::string::npos) << s;
    }
  }
  EXPECT_EQ(skipped, 2);
  // The good line's image is delivered, with its stamp.
  int images = 0;
  while (true) {
    auto e = (*reader)->next();
    ASSERT_TRUE(e);
    if (!*e) break;
    if (const auto* im = std::get_if<dataset::ImageEvent>(&**e)) {
      ++images;
      EXPECT_EQ(im->stamp_ns, 1317042146067700000LL);  // 2011-09-26 13:02:26.0677 UTC
    }
  }
  EXPECT_EQ(images, 1);
  fs::remove_all(d);
}

// fuzz_euroc_dataset crash-2f3d5e29ae9d: a data.csv line whose file name is
// "." (the data folder itself): the folder opened as a stream and its first
// read threw (the replayer aborted). /dev/zero, named by an absolute path,
// would never end. Both are skipped with a warning naming them; the good
// image is delivered.
TEST(FuzzRegression, EurocDataCsvNamingAFolderOrADeviceSkipsThatLine) {
  const fs::path d = temp_dir("euroc");
  Rig rig;
  rig.cameras.push_back({"cam0", Camera(make_camera_model("pinhole-radtan", {45, 45, 32, 24, 0, 0, 0, 0}).value(), 64, 48),
                         Eigen::Isometry3d::Identity()});
  ASSERT_TRUE(write_rig_yaml(rig, (d / "rig.yaml").string()));
  write(d / "mav0" / "cam0" / "data.csv", "#timestamp [ns],filename\n100,good.png\n200,.\n300,/dev/zero\n");
  const unsigned char png[] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n', 0, 0, 0, 13, 'I', 'H', 'D', 'R',
                               0, 0, 0, 64, 0, 0, 0, 48, 8, 0, 0, 0, 0, 0, 0, 0, 0};
  write(d / "mav0" / "cam0" / "data" / "good.png", std::string(reinterpret_cast<const char*>(png), sizeof png));
  auto reader = dataset::open_euroc(d.string());
  ASSERT_TRUE(reader) << reader.message();
  std::vector<TimeNs> stamps;
  while (true) {
    auto e = (*reader)->next();
    ASSERT_TRUE(e) << e.message();
    if (!*e) break;
    if (const auto* im = std::get_if<dataset::ImageEvent>(&**e)) stamps.push_back(im->stamp_ns);
  }
  EXPECT_EQ(stamps, std::vector<TimeNs>{100});
  int folder = 0, device = 0;
  for (const auto& w : (*reader)->warnings()) {
    folder += w.find("data/.: is a folder; not read; skipped") != std::string::npos;
    device += w.find("/dev/zero (listed in ") != std::string::npos &&
              w.find("not a regular file (a device or a pipe?); not read; skipped") != std::string::npos;
  }
  EXPECT_EQ(folder, 1);
  EXPECT_EQ(device, 1);
  fs::remove_all(d);
}

namespace {
std::vector<std::uint8_t> jpeg_claiming(int side, bool progressive) {
  cv::Mat m(8, 16, CV_8UC3);
  for (int r = 0; r < m.rows; ++r)
    for (int c = 0; c < m.cols; ++c) m.at<cv::Vec3b>(r, c) = cv::Vec3b(20 * r, 9 * c, 128);
  std::vector<std::uint8_t> j;
  EXPECT_TRUE(cv::imencode(".jpg", m, j, {cv::IMWRITE_JPEG_PROGRESSIVE, progressive ? 1 : 0}));
  // SOF0 / SOF2: FF C0|C2, length (2), precision (1), height (2), width (2).
  for (std::size_t i = 0; i + 9 < j.size(); ++i) {
    if (j[i] == 0xFF && (j[i + 1] == 0xC0 || j[i + 1] == 0xC2)) {
      j[i + 5] = j[i + 7] = static_cast<std::uint8_t>(side >> 8);
      j[i + 6] = j[i + 8] = static_cast<std::uint8_t>(side & 0xFF);
      return j;
    }
  }
  ADD_FAILURE() << "no SOF marker";
  return j;
}
}  // namespace

// A 16x8 colour JPEG whose frame header claims 16384 x 16384 (within the
// header guard): libjpeg decoded 16384 rows out of a few hundred bytes,
// inventing grey for all but the first (seconds, 256 MB; under the fuzzer's
// 10 s timeout, 25 s). Found by looking at the header-guard bound with the
// fuzz target (fuzz_image_decode); now the data ending early is an error.
TEST(FuzzRegression, BaselineJpegClaimingHugeSizeWithLittleDataIsAnError) {
  const auto r = image::decode_gray(jpeg_claiming(16384, false), "jpeg");
  EXPECT_EQ(error_of(r), "JPEG data does not decode: Corrupt JPEG data: premature end of data segment");
}

// The same as a progressive JPEG: libjpeg allocated (and zeroed) every DCT
// coefficient of 16384 x 16384 x 3 components (0.9 GB) and decoded nothing
// for 55 s. Now its working memory is bounded (limits::kMaxJpegDecodeBytes).
TEST(FuzzRegression, ProgressiveJpegClaimingHugeSizeIsRefusedBeforeAllocating) {
  const auto r = image::decode_gray(jpeg_claiming(16384, true), "jpeg");
  EXPECT_EQ(error_of(r), "JPEG of 16384x16384 px (progressive) needs more than the 512 MB a decode may use "
                         "(limits::kMaxJpegDecodeBytes); not decoded");
  // Unchanged, the same image decodes.
  cv::Mat m(8, 16, CV_8UC3, cv::Scalar(20, 90, 128));
  std::vector<std::uint8_t> j;
  ASSERT_TRUE(cv::imencode(".jpg", m, j, {cv::IMWRITE_JPEG_PROGRESSIVE, 1}));
  const auto ok = image::decode_gray(j, "jpeg");
  ASSERT_TRUE(ok) << ok.message();
  EXPECT_EQ(ok->size(), cv::Size(16, 8));
}

// A JPEG cut to a third: was decoded with the missing rows grey (a frame
// partly invented); now an error, as a cut PNG.
TEST(FuzzRegression, TruncatedJpegIsAnError) {
  cv::Mat m(93, 157, CV_8UC1);
  cv::randu(m, 0, 255);
  std::vector<std::uint8_t> j;
  ASSERT_TRUE(cv::imencode(".jpg", m, j));
  j.resize(j.size() / 3);
  EXPECT_EQ(error_of(image::decode_gray(j, "jpeg")), "JPEG data does not decode: Premature end of JPEG file");
}
