// Replayer -> recorder over DDS, in lockstep, in separate processes and with
// different vendors: the recording holds exactly the input (image and scan
// files byte for byte after MCAP -> folder), every frame was acknowledged,
// and the npm validator reads the recording.
#include <gtest/gtest.h>

#include <chrono>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/core/subprocess.hpp"
#include "common/dataset/convert.hpp"
#include "tests/dataset/dataset_fixtures.hpp"
#include "tests/mcap/validator_run.hpp"

using namespace omnislam;
using namespace std::chrono_literals;
namespace fs = std::filesystem;

namespace {

const std::string kReplayer = OMNISLAM_REPLAYER;
const std::string kRecorder = OMNISLAM_RECORDER;
const std::string kDeploy = OMNISLAM_DEPLOY_DIR;

struct ReplayRun {
  fs::path source, recording, restored;
  std::string replayer_output, recorder_output;
};

ReplayRun replay_into_recorder(const std::string& tag, const std::string& replayer_dds,
                         const std::string& recorder_dds, int domain, const std::string& encoding,
                         const omnislam::testing::FolderSpec& spec) {
  ReplayRun r;
  const fs::path dir = fs::path(::testing::TempDir()) / ("omnislam_replay_" + tag);
  fs::remove_all(dir);
  fs::create_directories(dir);
  r.source = dir / "source";
  r.recording = dir / "recording.mcap";
  r.restored = dir / "restored";
  omnislam::testing::write_euroc_folder(r.source, spec);
  const std::string config = kDeploy + "/transport-loopback-" + recorder_dds + ".yaml";
  Child recorder({kRecorder, r.recording.string(), "--ack", "--qos", "stream", "--cameras", "3",
                  "--compression", "lz4", "--chunk-size", "0.25", "--config", config, "--domain",
                  std::to_string(domain)},
                 {}, (dir / "recorder.log").string());
  EXPECT_TRUE(recorder.started());
  Child replayer({kReplayer, r.source.string(), "--lockstep", "--image-encoding", encoding,
                  "--ack-timeout", "30", "--wait-timeout", "30", "--progress", "0", "--config",
                  kDeploy + "/transport-loopback-" + replayer_dds + ".yaml", "--domain",
                  std::to_string(domain)},
                 {}, (dir / "replayer.log").string());
  EXPECT_TRUE(replayer.started());
  const int replayer_rc = replayer.wait(120s);
  recorder.terminate();
  const int recorder_rc = recorder.wait(30s);
  r.replayer_output = replayer.output();
  r.recorder_output = recorder.output();
  EXPECT_EQ(replayer_rc, 0) << r.replayer_output;
  EXPECT_EQ(recorder_rc, 0) << r.recorder_output;
  EXPECT_NE(r.replayer_output.find("0 ack timeouts"), std::string::npos) << r.replayer_output;
  return r;
}

void restore(const ReplayRun& r) {
  auto in = dataset::open_dataset(r.recording.string());
  ASSERT_TRUE(in.ok()) << in.message();
  auto out = dataset::EurocWriter::create(r.restored.string());
  ASSERT_TRUE(out.ok());
  auto st = dataset::dataset_to_folder(**in, **out, [](const dataset::ImageEvent& im) -> Result<std::vector<std::uint8_t>> {
    // Raw replays: re-encode with OpenCV; the test compares pixels then.
    cv::Mat m(static_cast<int>(im.height), static_cast<int>(im.width),
              im.encoding == "mono8" ? CV_8UC1 : CV_8UC3, const_cast<std::uint8_t*>(im.data.data()), im.step);
    cv::Mat bgr = m.clone();
    if (im.encoding == "rgb8") cv::cvtColor(m, bgr, cv::COLOR_RGB2BGR);
    std::vector<std::uint8_t> png;
    cv::imencode(".png", bgr, png);
    return png;
  });
  ASSERT_TRUE(st.ok()) << st.message();
  EXPECT_TRUE((*in)->warnings().empty()) << (*in)->warnings().front();
}

omnislam::testing::FolderSpec spec_for_test() {
  omnislam::testing::FolderSpec s;
  s.cameras = 3;
  s.frames = 8;
  s.width = 64;
  s.height = 48;
  s.colour = true;
  s.scans = 4;
  s.points = 2000;
  return s;
}

}  // namespace

TEST(ReplayRecord, LockstepPngFastDdsReplayerToCycloneRecorderIsLossless) {
  const auto spec = spec_for_test();
  const ReplayRun r = replay_into_recorder("png", "fastdds", "cyclone", 61, "png", spec);
  restore(r);
  std::size_t compared = 0;
  for (const auto& e : fs::recursive_directory_iterator(r.source / "mav0")) {
    if (!e.is_regular_file()) continue;
    const fs::path rel = fs::relative(e.path(), r.source);
    ASSERT_TRUE(fs::exists(r.restored / rel)) << rel;
    EXPECT_EQ(omnislam::testing::file_bytes(e.path()), omnislam::testing::file_bytes(r.restored / rel)) << rel;
    ++compared;
  }
  EXPECT_EQ(compared, 3u * 8 + 4 + 3 + 1);
  // Foxglove's reader agrees on every record and on the counts.
  nlohmann::json expected;
  for (int c = 0; c < 3; ++c) {
    auto& t = expected["topics"]["omnislam/cam/" + std::to_string(c) + "/image"];
    t["count"] = 8;
    for (int k = 0; k < 8; ++k) {
      t["messages"].push_back({{"trace.exposure_ns", std::to_string(spec.t0 + k * spec.frame_dt)},
                               {"trace.frame_seq", std::to_string(k)},
                               {"camera_index", std::to_string(c)},
                               {"encoding", "png"},
                               {"trace.stages[0].stage", "replayer"}});
    }
  }
  expected["topics"]["omnislam/lidar/scan"]["count"] = 4;
  expected["topics"]["omnislam/lidar/scan"]["messages"].push_back({{"num_points", "2000"}, {"time_offset_ns[0]", "0"}});
  expected["topics"]["omnislam/rig/calibration"]["count"] = 1;
  expected["compression"] = "lz4";
  const auto v = omnislam::testing::run_validator(OMNISLAM_NODE, OMNISLAM_MCAP_VALIDATOR, r.recording.string(), expected);
  EXPECT_EQ(v.exit_code, 0) << v.output;
}

TEST(ReplayRecord, LockstepRawCycloneReplayerToFastDdsRecorderKeepsEveryPixel) {
  const auto spec = spec_for_test();
  const ReplayRun r = replay_into_recorder("raw", "cyclone", "fastdds", 62, "raw", spec);
  restore(r);
  for (int c = 0; c < 3; ++c) {
    for (int k = 0; k < 8; ++k) {
      const fs::path p = r.restored / "mav0" / ("cam" + std::to_string(c)) / "data" /
                         (std::to_string(spec.t0 + k * spec.frame_dt) + ".png");
      cv::Mat got = cv::imread(p.string(), cv::IMREAD_UNCHANGED);
      ASSERT_FALSE(got.empty()) << p;
      const cv::Mat want = omnislam::testing::test_image(c, k, 64, 48, true);
      EXPECT_EQ(cv::norm(got, want, cv::NORM_INF), 0.0) << p;
    }
  }
  for (const auto& e : fs::directory_iterator(r.source / "mav0" / "lidar0" / "data")) {
    const fs::path rel = fs::relative(e.path(), r.source);
    EXPECT_EQ(omnislam::testing::file_bytes(e.path()), omnislam::testing::file_bytes(r.restored / rel)) << rel;
  }
}
