// The two-host recipe (docs/deploy.md) with the real services: the sensor
// computer (network namespace a, 198.18.0.1, Fast DDS) runs the replayer,
// the trackers and the depth registration; the compute computer (namespace
// b, 198.18.0.2, Cyclone DDS) runs the budget manager, the pose optimiser
// and the recorder. Only the veth link joins them. The poses must be exactly
// the in-process ones. Where namespaces cannot be created the test says why
// and is reported as skipped.
#include <thread>

#include "tests/deploy/netns.hpp"
#include "tests/integration/pipeline_fixture.hpp"

namespace omnislam::integration {
namespace {

using namespace std::chrono_literals;

std::string tmp(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("omnislam_integration_" + name)).string();
}

TEST(MultiHostPipeline, ServicesSplitAcrossTwoNamespacesGiveExactlyTheInProcessPoses) {
  fixtures::NetnsPair ns;
  if (!ns.ok()) GTEST_SKIP() << "cannot create network namespaces here (needs root / CAP_NET_ADMIN): " << ns.error();
  const std::string seq = simulate(tmp("seq_ladybug5"), 2.0, 7);
  const auto reference = reference_poses(seq);
  ASSERT_FALSE(reference.empty());
  const std::string recording = tmp("multihost.mcap");
  std::filesystem::remove(recording);
  const std::vector<std::string> env = {"OMNISLAM_DOMAIN_ID=4"};
  Child compute(ns.in_b({OMNISLAM_LAUNCH, kDeploy + "/launch/compute-host.yaml", "--rig", seq + "/rig.yaml", "--set",
                         "recording=" + recording, "--status-every", "0", "--log-dir", tmp("multihost_compute")}),
                env, tmp("multihost_compute.log"));
  Child sensor(ns.in_a({OMNISLAM_LAUNCH, kDeploy + "/launch/sensor-host.yaml", "--dataset", seq, "--status-every", "0",
                        "--log-dir", tmp("multihost_sensor")}),
               env, tmp("multihost_sensor.log"));
  const int sensor_code = sensor.wait(400s);
  // The compute host runs until told to stop (a vehicle computer would keep running).
  std::this_thread::sleep_for(1s);
  compute.terminate();
  const int compute_code = compute.wait(60s);
  ASSERT_EQ(sensor_code, 0) << sensor.output() << "\ncompute host:\n" << compute.output();
  EXPECT_EQ(compute_code, 130) << compute.output();
  EXPECT_NE(sensor.output().find(" 0 ack timeouts"), std::string::npos) << sensor.output();
  EXPECT_EQ(compare_exactly(reference, recorded_poses(recording), "split across namespaces"), 0)
      << "sensor host:\n" << sensor.output() << "\ncompute host:\n" << compute.output();
}

}  // namespace
}  // namespace omnislam::integration
