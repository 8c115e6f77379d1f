// deploy/launch/ros2-live.yaml expands to the services of the live ROS 2
// recipe (docs/ros2.md): the input adapter with the rig and the topics, one
// tracker per camera of the rig, depth registration with a LiDAR, the budget
// manager, the optimiser and the output bridge; without a LiDAR the budget
// manager does not wait for depths. (omnislam-launch --dry-run: nothing runs.)
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>

#include "common/camera/pinhole_radtan.hpp"
#include "common/camera/rig_io.hpp"
#include "common/core/subprocess.hpp"

using namespace omnislam;
using namespace std::chrono_literals;

namespace {
std::string tmp(const std::string& name) { return (std::filesystem::path(::testing::TempDir()) / name).string(); }

std::string dry_run(const std::vector<std::string>& extra, const std::string& log) {
  std::vector<std::string> argv = {OMNISLAM_LAUNCH_EXE, std::string(OMNISLAM_DEPLOY_DIR) + "/launch/ros2-live.yaml",
                                   "--dry-run"};
  argv.insert(argv.end(), extra.begin(), extra.end());
  Child c(argv, {}, tmp(log));
  EXPECT_EQ(c.wait(30s), 0) << c.output();
  return c.output();
}
}  // namespace

TEST(Ros2Launch, TheLiveLaunchFileRunsTheAdaptersAroundTheRealTimePipeline) {
  Rig rig;
  for (int i = 0; i < 3; ++i)
    rig.cameras.push_back({"cam" + std::to_string(i), Camera(PinholeRadtan<double>::make_default(), 64, 48),
                           Eigen::Isometry3d::Identity()});
  rig.lidar = RigLidar{"os_lidar", Eigen::Isometry3d::Identity()};
  const std::string rig_file = tmp("omnislam_ros2_launch_rig.yaml");
  ASSERT_TRUE(write_rig_yaml(rig, rig_file).ok());
  const std::string out = dry_run({"--rig", rig_file, "--set", "ros2_images=/a/image_raw,/b/image_raw,/c/image_raw/compressed",
                                   "--set", "ros2_cloud=/os/points"},
                                  "omnislam_ros2_launch.txt");
  EXPECT_NE(out.find("ros2_input: omnislam-ros2-input --rig " + rig_file +
                     " --image /a/image_raw,/b/image_raw,/c/image_raw/compressed --cloud /os/points"),
            std::string::npos)
      << out;
  for (const char* s : {"tracker_0: ", "tracker_1: ", "tracker_2: ", "depth_registration: ", "budget_manager: ",
                        "pose_optimiser: ", "ros2_bridge: omnislam-ros2-bridge --base-frame base_link"})
    EXPECT_NE(out.find(s), std::string::npos) << s << "\n" << out;
  EXPECT_EQ(out.find("tracker_3"), std::string::npos) << out;
  EXPECT_EQ(out.find("replayer"), std::string::npos) << out;
  EXPECT_EQ(out.find("recorder"), std::string::npos) << out;  // record=false

  const std::string no_lidar = dry_run({"--rig", rig_file, "--no-lidar", "--set", "ros2_images=/a,/b,/c", "--set",
                                        "record=true", "--set", "recording=x.mcap"},
                                       "omnislam_ros2_launch_no_lidar.txt");
  EXPECT_EQ(no_lidar.find("depth_registration"), std::string::npos) << no_lidar;
  EXPECT_NE(no_lidar.find("budget_manager: omnislam-budget-manager --no-depth"), std::string::npos) << no_lidar;
  EXPECT_NE(no_lidar.find("recorder: omnislam-record x.mcap"), std::string::npos) << no_lidar;
}
