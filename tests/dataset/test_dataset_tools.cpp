// The command-line tools end to end (no DDS): omnislam-convert folder ->
// MCAP -> folder, omnislam-mcap-info on a complete, a truncated and a
// foreign file, omnislam-convert --foxglove on a complete and a truncated
// file and on inputs it cannot take.
#include <gtest/gtest.h>

#include <chrono>
#include <regex>

#include "common/core/subprocess.hpp"
#include "tests/dataset/dataset_fixtures.hpp"

using namespace omnislam;
using namespace std::chrono_literals;
namespace fs = std::filesystem;

namespace {

struct Ran {
  int rc;
  std::string out;
};
Ran run(const std::vector<std::string>& argv, const std::string& log) {
  Child c(argv, {}, log);
  EXPECT_TRUE(c.started()) << argv[0];
  Ran r;
  r.rc = c.wait(60s);
  r.out = c.output();
  return r;
}

}  // namespace

TEST(Tools, ConvertRoundTripAndMcapInfoOnCompleteAndTruncatedFiles) {
  const fs::path dir = fs::path(::testing::TempDir()) / "omnislam_tools";
  fs::remove_all(dir);
  fs::create_directories(dir);
  omnislam::testing::FolderSpec spec;
  spec.colour = true;
  spec.frames = 6;
  omnislam::testing::write_euroc_folder(dir / "src", spec);
  // EuRoC ground truth travels as an MCAP attachment.
  fs::create_directories(dir / "src" / "mav0" / "state_groundtruth_estimate0");
  std::ofstream(dir / "src" / "mav0" / "state_groundtruth_estimate0" / "data.csv")
      << "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z []\n"
      << spec.t0 << ",1,2,3,1,0,0,0\n";
  const std::string mcap = (dir / "run.mcap").string();
  auto to_mcap = run({OMNISLAM_CONVERT, (dir / "src").string(), mcap, "--compression", "lz4", "--chunk-size", "0.005"},
                     (dir / "convert1.log").string());
  ASSERT_EQ(to_mcap.rc, 0) << to_mcap.out;
  EXPECT_NE(to_mcap.out.find("12 images"), std::string::npos) << to_mcap.out;
  auto back = run({OMNISLAM_CONVERT, mcap, (dir / "back").string()}, (dir / "convert2.log").string());
  ASSERT_EQ(back.rc, 0) << back.out;
  std::size_t files = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir / "src" / "mav0")) {
    if (!e.is_regular_file()) continue;
    const fs::path rel = fs::relative(e.path(), dir / "src");
    EXPECT_EQ(omnislam::testing::file_bytes(e.path()), omnislam::testing::file_bytes(dir / "back" / rel)) << rel;
    ++files;
  }
  EXPECT_EQ(files, 12u + 2 + 2 + 1 + 1);  // images, scans, csvs, ground truth
  for (const char* f : {"rig.yaml", "camchain.yaml"}) {
    EXPECT_EQ(omnislam::testing::file_bytes(dir / "src" / f), omnislam::testing::file_bytes(dir / "back" / f)) << f;
  }

  auto info = run({OMNISLAM_MCAP_INFO, mcap}, (dir / "info1.log").string());
  ASSERT_EQ(info.rc, 0) << info.out;
  EXPECT_NE(info.out.find("summary:     yes"), std::string::npos) << info.out;
  EXPECT_NE(info.out.find("attachments: 3"), std::string::npos) << info.out;  // rig.yaml, camchain.yaml, ground truth
  EXPECT_NE(info.out.find("messages:    15"), std::string::npos) << info.out;  // 1 + 12 + 2
  EXPECT_TRUE(std::regex_search(info.out, std::regex("omnislam/cam/1/image +omnislam::msg::Image \\(omgidl\\) +6 ")))
      << info.out;
  EXPECT_TRUE(std::regex_search(info.out, std::regex("chunks: +[0-9]+  lz4: [0-9]+"))) << info.out;
  // 6 images 50 ms apart: 5 intervals in 0.25 s = 20 Hz (the span runs to the last scan,
  // so the rate is computed over the file's duration: 5 / 0.25).
  auto verify = run({OMNISLAM_MCAP_INFO, mcap, "--verify"}, (dir / "info2.log").string());
  ASSERT_EQ(verify.rc, 0) << verify.out;
  EXPECT_EQ(verify.out.find("warning"), std::string::npos) << verify.out;
  EXPECT_NE(verify.out.find("messages:    15"), std::string::npos) << verify.out;

  // Cut inside the data section (at 80 % of the Footer's summary_start): no
  // summary, the complete chunks counted, a warning naming the file.
  auto bytes = omnislam::testing::file_bytes(mcap);
  std::uint64_t summary_start = 0;
  for (int i = 0; i < 8; ++i) summary_start |= std::uint64_t(bytes[bytes.size() - 28 + i]) << (8 * i);
  ASSERT_GT(summary_start, 0u);
  ASSERT_LT(summary_start, bytes.size());
  const std::string cut = (dir / "cut.mcap").string();
  std::ofstream(cut, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), summary_start * 4 / 5);
  auto trunc = run({OMNISLAM_MCAP_INFO, cut}, (dir / "info3.log").string());
  ASSERT_EQ(trunc.rc, 0) << trunc.out;
  EXPECT_NE(trunc.out.find("summary:     none (records scanned)"), std::string::npos) << trunc.out;
  EXPECT_NE(trunc.out.find("warning: " + cut + ": no usable summary"), std::string::npos) << trunc.out;
  EXPECT_NE(trunc.out.find("truncated at offset"), std::string::npos) << trunc.out;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(trunc.out, m, std::regex("messages: +([0-9]+)"))) << trunc.out;
  EXPECT_GT(std::stoi(m[1]), 0);
  EXPECT_LT(std::stoi(m[1]), 15);

  // Not an MCAP file; not a dataset.
  auto foreign = run({OMNISLAM_MCAP_INFO, (dir / "src" / "rig.yaml").string()}, (dir / "info4.log").string());
  EXPECT_EQ(foreign.rc, 2);
  EXPECT_NE(foreign.out.find("not an MCAP file"), std::string::npos) << foreign.out;
  auto bad = run({OMNISLAM_CONVERT, (dir / "nothing").string(), (dir / "x.mcap").string()}, (dir / "convert3.log").string());
  EXPECT_EQ(bad.rc, 2);
  EXPECT_NE(bad.out.find((dir / "nothing").string() + ": does not exist"), std::string::npos) << bad.out;
}

TEST(Tools, ConvertForFoxgloveAddsTheLiveChannelsKeepsEverythingAndNamesWhatItCannotTake) {
  // (tests/live_view checks the converted channels of a whole pipeline's recording with Foxglove's
  // own MCAP library; here the tool's own behaviour on a dataset MCAP: calibration and images only.)
  const fs::path dir = fs::path(::testing::TempDir()) / "omnislam_tools_foxglove";
  fs::remove_all(dir);
  fs::create_directories(dir);
  omnislam::testing::FolderSpec spec;
  spec.frames = 6;
  omnislam::testing::write_euroc_folder(dir / "src", spec);
  const std::string mcap = (dir / "in.mcap").string(), out = (dir / "fox.mcap").string();
  ASSERT_EQ(run({OMNISLAM_CONVERT, (dir / "src").string(), mcap}, (dir / "c1.log").string()).rc, 0);
  // Every image is 50 ms after the last: at --thumbnail-hz 10, every second one.
  auto fox = run({OMNISLAM_CONVERT, "--foxglove", mcap, out, "--thumbnail-hz", "10"}, (dir / "c2.log").string());
  ASSERT_EQ(fox.rc, 0) << fox.out;
  EXPECT_NE(fox.out.find("15 messages copied"), std::string::npos) << fox.out;
  EXPECT_NE(fox.out.find("live/tf/cameras: 1\n"), std::string::npos) << fox.out;
  EXPECT_NE(fox.out.find("live/scene: 1\n"), std::string::npos) << fox.out;
  EXPECT_NE(fox.out.find("live/cam/0/image: 3\n"), std::string::npos) << fox.out;
  EXPECT_NE(fox.out.find("live/cam/1/image: 3\n"), std::string::npos) << fox.out;
  auto info = run({OMNISLAM_MCAP_INFO, out, "--verify"}, (dir / "i1.log").string());
  ASSERT_EQ(info.rc, 0) << info.out;
  EXPECT_EQ(info.out.find("warning"), std::string::npos) << info.out;
  EXPECT_NE(info.out.find("messages:    23"), std::string::npos) << info.out;  // 15 + 2 (cameras, scene) + 2 x 3
  EXPECT_NE(info.out.find("attachments: 2"), std::string::npos) << info.out;   // rig.yaml, camchain.yaml kept
  EXPECT_TRUE(std::regex_search(info.out, std::regex("live/cam/1/image +foxglove.CompressedImage \\(jsonschema\\) +3 ")))
      << info.out;
  EXPECT_TRUE(std::regex_search(info.out, std::regex("omnislam/cam/1/image +omnislam::msg::Image \\(omgidl\\) +6 ")))
      << info.out;

  // A recording cut short: what is complete is converted, the cut is named; the output is whole.
  auto bytes = omnislam::testing::file_bytes(mcap);
  const std::string cut = (dir / "cut.mcap").string();
  std::ofstream(cut, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), bytes.size() / 2);
  auto part = run({OMNISLAM_CONVERT, "--foxglove", cut, (dir / "cut_fox.mcap").string()}, (dir / "c3.log").string());
  ASSERT_EQ(part.rc, 0) << part.out;
  EXPECT_NE(part.out.find("warning: " + cut), std::string::npos) << part.out;
  EXPECT_EQ(run({OMNISLAM_MCAP_INFO, (dir / "cut_fox.mcap").string(), "--verify"}, (dir / "i2.log").string()).rc, 0);

  // Inputs it cannot take: exit 2, the input named, no output left behind.
  auto folder = run({OMNISLAM_CONVERT, "--foxglove", (dir / "src").string(), (dir / "x.mcap").string()},
                    (dir / "c4.log").string());
  EXPECT_EQ(folder.rc, 2);
  EXPECT_NE(folder.out.find((dir / "src").string() + " is not an MCAP file"), std::string::npos) << folder.out;
  auto foreign = run({OMNISLAM_CONVERT, "--foxglove", (dir / "src" / "rig.yaml").string(), (dir / "y.mcap").string()},
                     (dir / "c5.log").string());
  EXPECT_EQ(foreign.rc, 1);
  EXPECT_NE(foreign.out.find("rig.yaml"), std::string::npos) << foreign.out;
  EXPECT_NE(foreign.out.find("not an MCAP file"), std::string::npos) << foreign.out;
  auto to_folder = run({OMNISLAM_CONVERT, "--foxglove", mcap, (dir / "folder").string()}, (dir / "c6.log").string());
  EXPECT_EQ(to_folder.rc, 2);
  EXPECT_NE(to_folder.out.find("must be an MCAP file"), std::string::npos) << to_folder.out;
  auto no_mode = run({OMNISLAM_CONVERT, mcap, (dir / "z.mcap").string(), "--thumbnail-hz", "1"}, (dir / "c7.log").string());
  EXPECT_NE(no_mode.rc, 0);
  EXPECT_NE(no_mode.out.find("--thumbnail-hz requires --foxglove"), std::string::npos) << no_mode.out;
  for (const char* f : {"x.mcap", "y.mcap", "folder", "z.mcap"}) EXPECT_FALSE(fs::exists(dir / f)) << f;
}

TEST(Tools, ConvertToRawPixelsIntoTheInputFolderAttachesNotItself) {
  // --image-encoding raw: the images as pixels (the replayer's decode), and an
  // output written inside the input folder is not attached to itself
  // (it was: every reader of the file then loaded half of it at open).
  const fs::path dir = fs::path(::testing::TempDir()) / "omnislam_tools_raw";
  fs::remove_all(dir);
  omnislam::testing::FolderSpec spec;
  spec.frames = 4;
  omnislam::testing::write_euroc_folder(dir, spec);
  const std::string mcap = (dir / "raw.mcap").string();
  auto r = run({OMNISLAM_CONVERT, dir.string(), mcap, "--image-encoding", "raw", "--compression", "lz4"},
               (fs::path(::testing::TempDir()) / "omnislam_convert_raw.log").string());
  ASSERT_EQ(r.rc, 0) << r.out;
  auto info = run({OMNISLAM_MCAP_INFO, mcap}, (fs::path(::testing::TempDir()) / "omnislam_info_raw.log").string());
  ASSERT_EQ(info.rc, 0) << info.out;
  EXPECT_NE(info.out.find("attachments: 2"), std::string::npos) << info.out;  // rig.yaml, camchain.yaml: not raw.mcap
  // Back to a folder: the images come back as the same pixels (PNG-encoded
  // again, so compare decoded pixels, not bytes).
  auto back = run({OMNISLAM_CONVERT, mcap, (dir.parent_path() / "omnislam_tools_raw_back").string()},
                  (fs::path(::testing::TempDir()) / "omnislam_convert_raw_back.log").string());
  ASSERT_EQ(back.rc, 0) << back.out;
  for (int k = 0; k < spec.frames; ++k) {
    const std::string name = std::to_string(spec.t0 + k * spec.frame_dt) + ".png";
    const cv::Mat a = cv::imread((dir / "mav0" / "cam0" / "data" / name).string(), cv::IMREAD_UNCHANGED);
    const cv::Mat b = cv::imread((dir.parent_path() / "omnislam_tools_raw_back" / "mav0" / "cam0" / "data" / name).string(),
                                 cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(a.empty());
    ASSERT_FALSE(b.empty()) << name;
    EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0) << name;
  }
}
