// Writes the seed corpus of the fuzz targets (tests/fuzz/corpus/<target>/)
// with the project's own writers: mcap::Writer / ContractMcapWriter,
// msg::encode, write_rig_yaml / format_kalibr_camchain, write_resume_state,
// the replayer's image wire encoding and OpenCV's PNG / JPEG encoders; a few
// small texts (trajectories, CamOdoCal, config sections) are written out
// here. Run through tools/make-fuzz-corpus (which adds the dataset targets'
// own seeds and the deploy/ files); the output is deterministic.
//
//   fuzz_make_corpus OUT_DIR
#include <cmath>
#include <map>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <tuple>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "common/camera/default_cameras.hpp"
#include "common/camera/double_sphere.hpp"
#include "common/camera/eucm.hpp"
#include "common/camera/kannala_brandt.hpp"
#include "common/camera/mei.hpp"
#include "common/camera/pinhole_radtan.hpp"
#include "common/camera/rig_io.hpp"
#include "common/dataset/contract_mcap.hpp"
#include "common/mcap/writer.hpp"
#include "common/msg/cdr.hpp"
#include "common/msg/messages.hpp"
#include "common/msg/rig_calibration.hpp"
#include "services/pose_optimiser/resume_state.hpp"
#include "tests/fuzz/fuzz_support.hpp"

using namespace omnislam;
namespace fs = std::filesystem;

namespace {

fs::path g_out;

void put(const std::string& target, const std::string& name, std::string_view bytes) {
  fs::create_directories(g_out / target);
  fuzz::write_file(g_out / target / name, bytes);
}
void put(const std::string& target, const std::string& name, const std::vector<std::uint8_t>& bytes) {
  put(target, name, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}
std::string file_text(const fs::path& p) {
  std::string s;
  if (std::FILE* f = std::fopen(p.c_str(), "rb")) {
    char buf[4096];
    for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, f)) > 0;) s.append(buf, n);
    std::fclose(f);
  }
  return s;
}
void check(const Status& s, const char* what) {
  if (!s) {
    std::fprintf(stderr, "fuzz_make_corpus: %s: %s\n", what, s.message().c_str());
    std::exit(1);
  }
}

Eigen::Isometry3d pose(double yaw, double x, double y, double z) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(x, y, z);
  return T;
}

Rig small_rig(bool all_models) {
  Rig rig;
  auto add = [&](const std::string& name, Camera cam, double yaw) {
    rig.cameras.push_back({name, std::move(cam), pose(yaw, 0.1 * rig.cameras.size(), 0, 0)});
  };
  add("cam0", make_default_camera<PinholeRadtan<double>>(), 0.0);
  add("cam1", make_default_camera<KannalaBrandt<double>>(), M_PI / 2);
  if (all_models) {
    add("cam2", make_default_camera<Mei<double>>(), M_PI);
    add("cam3", make_default_camera<DoubleSphere<double>>(), -M_PI / 2);
    add("cam4", make_default_camera<ExtendedUnified<double>>(), 0.3);
  }
  rig.lidar = RigLidar{"lidar0", pose(0.1, 0, 0, 0.3)};
  return rig;
}

msg::Trace trace(std::uint64_t seq, std::int64_t stamp_ns) {
  msg::Trace t;
  t.frame_seq(seq);
  t.exposure_ns(stamp_ns);
  return t;
}

std::vector<std::uint8_t> png_gray(int w, int h, int depth) {
  cv::Mat m(h, w, depth == 16 ? CV_16UC1 : CV_8UC1);
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < w; ++c) {
      if (depth == 16) m.at<std::uint16_t>(r, c) = static_cast<std::uint16_t>(1000 * r + 37 * c);
      else m.at<std::uint8_t>(r, c) = static_cast<std::uint8_t>(16 * r + 5 * c);
    }
  std::vector<std::uint8_t> out;
  cv::imencode(".png", m, out);
  return out;
}
std::vector<std::uint8_t> encoded_colour(const char* ext, int w, int h, std::vector<int> params = {}) {
  cv::Mat m(h, w, CV_8UC3);
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < w; ++c) m.at<cv::Vec3b>(r, c) = cv::Vec3b(static_cast<std::uint8_t>(20 * r), static_cast<std::uint8_t>(9 * c), 128);
  std::vector<std::uint8_t> out;
  cv::imencode(ext, m, out, params);
  return out;
}
std::vector<std::uint8_t> jpeg_gray(int w, int h, bool progressive) {
  cv::Mat m(h, w, CV_8UC1);
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < w; ++c) m.at<std::uint8_t>(r, c) = static_cast<std::uint8_t>(11 * r + 3 * c);
  std::vector<std::uint8_t> out;
  cv::imencode(".jpg", m, out, {cv::IMWRITE_JPEG_QUALITY, 80, cv::IMWRITE_JPEG_PROGRESSIVE, progressive ? 1 : 0});
  return out;
}
std::string sel(int k) { return std::string(1, static_cast<char>(k)); }
std::vector<std::uint8_t> with_selector(std::uint8_t sel, const std::vector<std::uint8_t>& bytes) {
  std::vector<std::uint8_t> v{sel};
  v.insert(v.end(), bytes.begin(), bytes.end());
  return v;
}

// ---- per target ----

void images() {
  const auto png8 = png_gray(16, 12, 8), png16 = png_gray(9, 7, 16), pngc = encoded_colour(".png", 10, 6);
  const auto jpg = jpeg_gray(16, 16, false), jpgp = jpeg_gray(24, 16, true),
             jpgc = encoded_colour(".jpg", 16, 8, {cv::IMWRITE_JPEG_QUALITY, 70});
  // fuzz_image_decode: bit 0 jpeg, bit 1 the message's size from the header.
  put("fuzz_image_decode", "png-gray8", with_selector(2, png8));
  put("fuzz_image_decode", "png-gray16", with_selector(2, png16));
  put("fuzz_image_decode", "png-rgb", with_selector(2, pngc));
  put("fuzz_image_decode", "png-size-mismatch", with_selector(0, png8));
  put("fuzz_image_decode", "jpeg-gray", with_selector(3, jpg));
  put("fuzz_image_decode", "jpeg-progressive", with_selector(3, jpgp));
  put("fuzz_image_decode", "jpeg-colour", with_selector(3, jpgc));
  // fuzz_image_wire: 0 png -> raw, 1 jpeg -> raw, 4..7 raw mono8 / mono16 / rgb8 / bgr8 -> png.
  put("fuzz_image_wire", "png-gray8", with_selector(0, png8));
  put("fuzz_image_wire", "png-gray16", with_selector(0, png16));
  put("fuzz_image_wire", "png-rgb", with_selector(0, pngc));
  put("fuzz_image_wire", "jpeg-gray", with_selector(1, jpg));
  put("fuzz_image_wire", "jpeg-colour", with_selector(1, jpgc));
  auto raw = [](std::uint8_t sel, std::uint32_t w, std::uint32_t h, std::uint32_t bpp) {
    std::vector<std::uint8_t> v{sel};
    const std::uint32_t step = w * bpp;
    for (std::uint32_t x : {w, h, step})
      for (int b = 0; b < 4; ++b) v.push_back(static_cast<std::uint8_t>(x >> (8 * b)));
    for (std::uint32_t k = 0; k < step * h; ++k) v.push_back(static_cast<std::uint8_t>(k * 7));
    return v;
  };
  put("fuzz_image_wire", "raw-mono8", raw(4, 8, 4, 1));
  put("fuzz_image_wire", "raw-mono16", raw(5, 5, 3, 2));
  put("fuzz_image_wire", "raw-rgb8", raw(6, 4, 3, 3));
  put("fuzz_image_wire", "raw-bgr8", raw(7, 3, 2, 3));
}

template <class T>
void cdr_seed(std::size_t index, const T& m, const std::string& name) {
  auto bytes = msg::encode(m);
  check(bytes ? Status{} : Status(bytes.error()), "encode");
  put("fuzz_cdr", name, with_selector(static_cast<std::uint8_t>(index), *bytes));
}

template <std::size_t... I>
void cdr_defaults(std::index_sequence<I...>) {
  (cdr_seed(I, std::tuple_element_t<I, msg::TopicTypes>{},
            std::string("default-") + (msg::type_name_v<std::tuple_element_t<I, msg::TopicTypes>> + 15)),
   ...);
}

template <class T>
constexpr std::size_t type_index() {
  return []<std::size_t... I>(std::index_sequence<I...>) {
    std::size_t k = 0;
    ((std::is_same_v<T, std::tuple_element_t<I, msg::TopicTypes>> ? (k = I) : 0), ...);
    return k;
  }(std::make_index_sequence<std::tuple_size_v<msg::TopicTypes>>{});
}

msg::Image image_msg() {
  msg::Image im;
  im.trace(trace(3, 1'000'000'000));
  im.camera_index(1);
  im.width(4);
  im.height(2);
  im.step(4);
  im.encoding("mono8");
  im.data({1, 2, 3, 4, 5, 6, 7, 8});
  return im;
}
msg::PointCloud cloud_msg() {
  msg::PointCloud pc;
  pc.trace(trace(3, 1'000'000'000));
  pc.sensor_name("lidar0");
  pc.num_points(2);
  pc.xyz({1.f, 2.f, 3.f, -1.f, 0.5f, 4.f});
  pc.intensity({10.f, 20.f});
  pc.ring({0, 1});
  pc.time_offset_ns({0, 50000});
  return pc;
}
msg::RigPose pose_msg(std::uint64_t seq, std::int64_t stamp_ns, double x) {
  msg::RigPose p;
  p.trace(trace(seq, stamp_ns));
  p.T_world_rig(msg::to_msg(pose(0.01 * seq, x, 0.5 * x, 0)));
  p.state(msg::TRACKING_METRIC);
  p.num_observations(40);
  p.num_inliers(35);
  return p;
}

void cdr() {
  cdr_defaults(std::make_index_sequence<std::tuple_size_v<msg::TopicTypes>>{});
  cdr_seed(type_index<msg::Image>(), image_msg(), "image-mono8");
  cdr_seed(type_index<msg::PointCloud>(), cloud_msg(), "pointcloud");
  cdr_seed(type_index<msg::RigCalibration>(), msg::to_msg(small_rig(true), "rig", 5), "rigcalibration");
  cdr_seed(type_index<msg::RigPose>(), pose_msg(7, 2'000'000'000, 1.5), "rigpose");
  msg::FeatureSet fs;
  fs.trace(trace(3, 1'000'000'000));
  fs.image_width(752);
  fs.image_height(480);
  fs.quota(100);
  fs.num_candidates(2);
  msg::Feature f;
  f.id(7);
  f.u(10.5f);
  f.v(20.25f);
  f.bearing_cam({0.f, 0.f, 1.f});
  f.descriptor(std::vector<std::uint8_t>(32, 0x5a));
  fs.features({f, f});
  cdr_seed(type_index<msg::FeatureSet>(), fs, "featureset");
}

void mcap_files() {
  // mcap::Writer with ContractMcapWriter's schema names and encodings, but a
  // one-line schema text instead of the whole contract IDL (20 kB a schema):
  // the readers match on the name and encoding only, and seeds stay small.
  const fs::path tmp = g_out / ".tmp.mcap";
  auto one = [&](const std::string& name, mcap::Compression c, std::uint64_t chunk_size, bool summary) {
    mcap::WriterOptions o;
    o.compression = c;
    o.chunk_size = chunk_size;
    auto w = mcap::Writer::open(tmp.string(), o);
    check(w ? Status{} : Status(w.error()), "mcap open");
    auto& W = **w;
    std::map<std::string, std::uint16_t> channels;
    std::uint32_t seq = 0;
    auto write = [&](const std::string& topic, const auto& m, std::uint64_t t) {
      using T = std::decay_t<decltype(m)>;
      if (!channels.count(topic)) {
        const std::string idl = std::string("module omnislam { module msg { /* ") + msg::type_name_v<T> + " */ }; };";
        auto sid = W.add_schema(msg::type_name_v<T>, dataset::kSchemaEncoding,
                                std::span(reinterpret_cast<const std::uint8_t*>(idl.data()), idl.size()));
        check(sid ? Status{} : Status(sid.error()), "schema");
        auto cid = W.add_channel(*sid, topic, dataset::kMessageEncoding);
        check(cid ? Status{} : Status(cid.error()), "channel");
        channels[topic] = *cid;
      }
      auto bytes = msg::encode(m);
      check(bytes ? Status{} : Status(bytes.error()), "encode");
      check(W.write_message(channels[topic], seq++, t, t, *bytes), "message");
    };
    write("omnislam/rig/calibration", msg::to_msg(small_rig(false), "rig", 1), 1);
    for (int k = 0; k < 3; ++k) {
      const std::uint64_t t = 1'000'000'000ull + 100'000'000ull * k;
      auto im = image_msg();
      im.trace(trace(k, static_cast<std::int64_t>(t)));
      write("omnislam/cam/0/image", im, t);
      if (k == 1) write("omnislam/lidar/points", cloud_msg(), t);
      write("omnislam/rig/pose", pose_msg(k, static_cast<std::int64_t>(t), 0.1 * k), t + 1);
    }
    if (summary) {
      check(W.close(), "close");
    } else {
      check(W.flush_chunk(), "flush");  // the file cut before its summary: the readers' linear scan
    }
    const std::string bytes = file_text(tmp);
    put("fuzz_mcap_reader", name, bytes);
    put("fuzz_mcap_dataset", name, bytes);
  };
  one("zstd-summary.mcap", mcap::Compression::Zstd, 4u << 20, true);
  one("lz4-small-chunks.mcap", mcap::Compression::Lz4, 200, true);
  one("none-cut.mcap", mcap::Compression::None, 300, false);
  fs::remove(tmp);
}

void camera_yaml() {
  const fs::path tmp = g_out / ".tmp.yaml";
  check(write_rig_yaml(small_rig(true), tmp.string()), "rig yaml");
  put("fuzz_rig_yaml", "rig-5-models.yaml", file_text(tmp));
  check(write_rig_yaml(small_rig(false), tmp.string()), "rig yaml");
  put("fuzz_rig_yaml", "rig-2-cameras.yaml", file_text(tmp));
  Rig kalibr = small_rig(false);
  kalibr.lidar.reset();
  auto chain = format_kalibr_camchain(kalibr);
  check(chain ? Status{} : Status(chain.error()), "camchain");
  put("fuzz_kalibr_yaml", "camchain-2.yaml", *chain);
  put("fuzz_kalibr_yaml", "camchain-imu.yaml",
      "cam0:\n  camera_model: pinhole\n  intrinsics: [458.6, 457.3, 367.2, 248.4]\n"
      "  distortion_model: radtan\n  distortion_coeffs: [-0.28, 0.07, 0.0002, 0.00002]\n"
      "  resolution: [752, 480]\n  T_cam_imu:\n  - [0.0148, -0.9998, 0.0041, -0.0216]\n"
      "  - [0.9998, 0.0148, 0.0257, -0.0647]\n  - [-0.0257, 0.0045, 0.9997, 0.0098]\n  - [0, 0, 0, 1]\n"
      "cam1:\n  camera_model: omni\n  intrinsics: [0.8, 260.0, 260.0, 320.0, 240.0]\n"
      "  distortion_model: radtan\n  distortion_coeffs: [0.0, 0.0, 0.0, 0.0]\n  resolution: [640, 480]\n"
      "  T_cn_cnm1:\n  - [1, 0, 0, -0.11]\n  - [0, 1, 0, 0]\n  - [0, 0, 1, 0]\n  - [0, 0, 0, 1]\n");
  fs::remove(tmp);
  put("fuzz_camodocal_yaml", "mei.yaml",
      "%YAML:1.0\n---\nmodel_type: MEI\ncamera_name: camera\nimage_width: 640\nimage_height: 480\n"
      "mirror_parameters:\n   xi: 1.6\ndistortion_parameters:\n   k1: -0.2\n   k2: 0.05\n   p1: 0.0001\n   p2: -0.0002\n"
      "projection_parameters:\n   gamma1: 700.0\n   gamma2: 700.0\n   u0: 320.0\n   v0: 240.0\n");
}

void trajectories() {
  // fuzz_trajectory: bits 0-1 tum / euroc / kitti / kitti + times.
  std::string tum = "# timestamp tx ty tz qx qy qz qw\n", euroc = "#timestamp,p_x,p_y,p_z,q_w,q_x,q_y,q_z\n",
              kitti, times;
  for (int k = 0; k < 4; ++k) {
    const double t = 1.5 + 0.1 * k, x = 0.2 * k, c = std::cos(0.05 * k), s = std::sin(0.05 * k);
    char line[256];
    std::snprintf(line, sizeof line, "%.6f %.4f %.4f 0.0 0.0 0.0 %.6f %.6f\n", t, x, 0.5 * x, std::sin(0.025 * k), std::cos(0.025 * k));
    tum += line;
    std::snprintf(line, sizeof line, "%lld,%.4f,%.4f,0.0,%.6f,0.0,0.0,%.6f\n", 1403636579763555584LL + 50'000'000LL * k, x,
                  0.5 * x, std::cos(0.025 * k), std::sin(0.025 * k));
    euroc += line;
    std::snprintf(line, sizeof line, "%.6f %.6f 0 %.4f %.6f %.6f 0 %.4f 0 0 1 0\n", c, -s, x, s, c, 0.5 * x);
    kitti += line;
    std::snprintf(line, sizeof line, "%.6f\n", 0.1 * k);
    times += line;
  }
  put("fuzz_trajectory", "tum.txt", sel(0) + tum);
  put("fuzz_trajectory", "euroc.csv", sel(1) + euroc);
  put("fuzz_trajectory", "kitti.txt", sel(2) + kitti);
  put("fuzz_trajectory", "kitti-times.txt", sel(3) + kitti + std::string(1, '\0') + times);
  put("fuzz_trajectory", "tum-duplicates.txt", sel(4) + tum + tum.substr(tum.find('\n') + 1));
}

void config_yaml() {
  // fuzz_config_yaml: 0 tracker, 1 budget, 2 depth, 3 transport.
  put("fuzz_config_yaml", "tracker.yaml", sel(0) + "tracker:\n  cell_size_px: 32\n  max_per_cell: 2\n  fast_threshold: 20\n  fast_nonmax: true\n");
  put("fuzz_config_yaml", "budget.yaml", sel(1) + "budget:\n  total_budget: 600\n  min_quota: 20\n  weight_inlier: 0.5\n");
  put("fuzz_config_yaml", "depth.yaml", sel(2) + "depth:\n  angular_radius_rad: 0.01\n  radius_per_beam_spacing: 1.5\n");
  put("fuzz_config_yaml", "transport.yaml",
      sel(3) + "transport:\n  backend: cyclone\n  domain_id: 7\n  qos_profiles_file: qos.yaml\n");
}

void resume_state() {
  optimiser::ResumeState s;
  s.written_unix_ns = 1'700'000'000'000'000'000;
  s.session = "launcher-1234";
  s.last_stamp_ns = 2'000'000'000;
  s.last_frame_seq = 20;
  s.state = msg::TRACKING_METRIC;
  s.map_version = 3;
  s.next_keyframe_id = 5;
  s.T_world_rig = pose(0.2, 1, 2, 0);
  s.recent_covariance = estimation::Matrix6d::Identity() * 1e-4;
  s.recent = {{1'900'000'000, pose(0.19, 0.9, 2, 0)}, {2'000'000'000, s.T_world_rig}};
  const fs::path tmp = g_out / ".tmp.state";
  check(optimiser::write_resume_state(tmp.string(), s), "resume state");
  put("fuzz_resume_state", "state.txt", file_text(tmp));
  fs::remove(tmp);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2 || std::string(argv[1]) == "--help") {
    std::printf("usage: fuzz_make_corpus OUT_DIR\nWrites the seed inputs of the fuzz targets into OUT_DIR/<target>/ "
                "(tools/make-fuzz-corpus; docs/robustness.md \"Fuzzing\").\n");
    return argc == 2 ? 0 : 2;
  }
  fuzz::quiet();
  g_out = argv[1];
  fs::create_directories(g_out);
  images();
  cdr();
  mcap_files();
  camera_yaml();
  trajectories();
  config_yaml();
  resume_state();
  std::printf("fuzz_make_corpus: seeds written to %s\n", g_out.c_str());
  return 0;
}
