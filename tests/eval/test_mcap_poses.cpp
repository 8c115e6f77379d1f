// Trajectories from our MCAP recordings: RigPoses written with the contract
// writer (in arrival order, one still initialising) come back as the poses
// put in, sorted, and a repeated stamp is an error unless allowed.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <sys/stat.h>
#include <unistd.h>

#include "common/dataset/contract_mcap.hpp"
#include "common/eval/evaluate.hpp"
#include "common/eval/mcap_poses.hpp"
#include "common/eval/report.hpp"
#include "common/eval/trajectory_io.hpp"
#include "common/msg/rig_calibration.hpp"
#include "common/transport/topics.hpp"

namespace omnislam::eval {
namespace {

msg::RigPose pose(std::int64_t stamp, const Eigen::Isometry3d& T, msg::TrackingState state) {
  msg::RigPose p;
  p.trace().exposure_ns(stamp);
  p.T_world_rig(msg::to_msg(T));
  p.state(state);
  return p;
}

Eigen::Isometry3d at(int k) {
  return Eigen::Translation3d(0.5 * k, std::sin(0.3 * k), 0.1) * Eigen::AngleAxisd(0.05 * k, Eigen::Vector3d::UnitZ());
}

TEST(McapPoses, RecordedRigPosesAreTheTrajectorySortedWithoutInitialisingOnes) {
  const std::string path = (std::filesystem::temp_directory_path() / "omnislam_mcap_poses.mcap").string();
  {
    auto w = dataset::ContractMcapWriter::open(path);
    ASSERT_TRUE(w.ok()) << w.message();
    ASSERT_TRUE((*w)->write(topics::kRigPose, pose(5, Eigen::Isometry3d::Identity(), msg::TRACKING_INITIALISING), 1).ok());
    for (int k : {0, 2, 1, 3, 4})  // arrival order is not stamp order
      ASSERT_TRUE((*w)->write(topics::kRigPose, pose(1000 + 100 * k, at(k), k == 3 ? msg::TRACKING_LOST : msg::TRACKING_METRIC), 2 + k).ok());
    ASSERT_TRUE((*w)->close().ok());
  }
  auto t = read_mcap_rig_poses(path);
  ASSERT_TRUE(t.ok()) << t.message();
  ASSERT_EQ(t->poses.size(), 5u);  // the initialising one is left out, the lost one kept
  for (int k = 0; k < 5; ++k) {
    EXPECT_EQ(t->poses[k].stamp, 1000 + 100 * k);
    EXPECT_TRUE(t->poses[k].T_world_body.isApprox(at(k), 1e-12)) << k;
  }
  // Through read_trajectory once installed, and evaluated against itself: zero error.
  install_mcap_reader();
  auto f = detect_format(path);
  ASSERT_TRUE(f.ok());
  auto t2 = read_trajectory(path, *f);
  ASSERT_TRUE(t2.ok()) << t2.message();
  auto e = evaluate(*t, *t2, EvaluationConfig{});
  ASSERT_TRUE(e.ok()) << e.message();
  EXPECT_LT(e->stats.max, 1e-12);

  {  // a repeated stamp (a restarted optimiser re-publishing)
    auto w = dataset::ContractMcapWriter::open(path);
    ASSERT_TRUE(w.ok());
    ASSERT_TRUE((*w)->write(topics::kRigPose, pose(1000, at(0), msg::TRACKING_METRIC), 1).ok());
    ASSERT_TRUE((*w)->write(topics::kRigPose, pose(1000, at(1), msg::TRACKING_METRIC), 2).ok());
    ASSERT_TRUE((*w)->close().ok());
  }
  auto dup = read_mcap_rig_poses(path);
  ASSERT_FALSE(dup.ok());
  EXPECT_NE(dup.message().find("two RigPoses for stamp 1000"), std::string::npos) << dup.message();
  ReadOptions allow;
  allow.allow_duplicate_stamps = true;
  auto kept = read_mcap_rig_poses(path, allow);
  ASSERT_TRUE(kept.ok());
  EXPECT_EQ(kept->dropped_duplicates, 1u);
  EXPECT_TRUE(kept->poses[0].T_world_body.isApprox(at(0), 1e-12));
  std::filesystem::remove(path);
}

// A recording cut short (a killed recorder, a copy that stopped): the poses
// of the complete chunks are evaluated, and the table and the JSON say the
// file was read with warnings instead of presenting the rest as the run.
TEST(McapPoses, ARecordingCutShortIsEvaluatedWithItsWarningsShown) {
  const std::string path =
      (std::filesystem::temp_directory_path() / ("omnislam_mcap_cut_" + std::to_string(::getpid()) + ".mcap")).string();
  {
    mcap::WriterOptions o;
    o.chunk_size = 2000;  // a few poses per chunk
    auto w = dataset::ContractMcapWriter::open(path, o);
    ASSERT_TRUE(w.ok()) << w.message();
    for (int k = 0; k < 200; ++k)
      ASSERT_TRUE((*w)->write(topics::kRigPose, pose(1000 + 100 * k, at(k), msg::TRACKING_METRIC), 1 + k).ok());
    ASSERT_TRUE((*w)->close().ok());
  }
  auto whole = read_mcap_rig_poses(path);
  ASSERT_TRUE(whole.ok()) << whole.message();
  ASSERT_EQ(whole->poses.size(), 200u);
  EXPECT_TRUE(whole->warnings.empty()) << ::testing::PrintToString(whole->warnings);
  std::filesystem::resize_file(path, std::filesystem::file_size(path) / 2);
  auto cut = read_mcap_rig_poses(path);
  ASSERT_TRUE(cut.ok()) << cut.message();
  EXPECT_GT(cut->poses.size(), 50u);
  EXPECT_LT(cut->poses.size(), 200u);  // (the second half is mostly indexes and the summary)
  ASSERT_FALSE(cut->warnings.empty());
  auto e = evaluate(*whole, *cut, EvaluationConfig{});
  ASSERT_TRUE(e.ok()) << e.message();
  EXPECT_LT(e->stats.max, 1e-12);  // what remains is right...
  const std::string table = format_table(*e);
  EXPECT_NE(table.find("READ WITH"), std::string::npos) << table;  // ...and said to be partial
  ASSERT_EQ(e->est_warnings.size(), cut->warnings.size());
  const std::string json_path = path + ".json";
  ASSERT_TRUE(write_json(*e, json_path).ok());
  std::ifstream in(json_path);
  const std::string json((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(json.find("\"warnings\""), std::string::npos);
  EXPECT_NE(json.find(cut->warnings.front().substr(0, 20)), std::string::npos) << json;
  std::filesystem::remove(json_path);
  std::filesystem::remove(path);
}

// Detecting the format reads the first line; on a pipe that line would be
// gone for the reader (the first poses silently lost): an error instead.
TEST(TrajectoryFormat, APipeNeedsItsFormatNamed) {
  const std::string fifo =
      (std::filesystem::temp_directory_path() / ("omnislam_traj_fifo_" + std::to_string(::getpid()))).string();
  std::filesystem::remove(fifo);
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  auto f = detect_format(fifo);  // must not open (and block on) the pipe
  ASSERT_FALSE(f.ok());
  EXPECT_NE(f.message().find("not a regular file"), std::string::npos) << f.message();
  EXPECT_NE(f.message().find("--ref-format"), std::string::npos) << f.message();
  std::filesystem::remove(fifo);
}

TEST(McapPoses, ARecordingWithoutPosesSaysSo) {
  const std::string path = (std::filesystem::temp_directory_path() / "omnislam_mcap_noposes.mcap").string();
  {
    auto w = dataset::ContractMcapWriter::open(path);
    ASSERT_TRUE(w.ok());
    msg::FrameAck a;
    ASSERT_TRUE((*w)->write(topics::kFrameAck, a, 1).ok());
    ASSERT_TRUE((*w)->close().ok());
  }
  auto t = read_mcap_rig_poses(path);
  ASSERT_FALSE(t.ok());
  EXPECT_NE(t.message().find("no omnislam/rig/pose messages"), std::string::npos) << t.message();
  EXPECT_NE(t.message().find(path), std::string::npos) << t.message();
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace omnislam::eval
