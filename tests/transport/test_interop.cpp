// Cross-vendor, cross-process: a Fast DDS publisher process and a Cyclone
// subscriber process (and the reverse) exchange every contract type over UDP
// loopback; a plain C client built with idlc follows poses from Fast DDS.
#include <gtest/gtest.h>

#include <chrono>
#include <string>

#include "common/core/subprocess.hpp"

using omnislam::Child;
using namespace std::chrono_literals;

#ifndef OMNISLAM_PROBE
#error "OMNISLAM_PROBE must name the dds probe binary"
#endif

namespace {

const std::string kProbe = OMNISLAM_PROBE;
const std::string kFollower = OMNISLAM_POSE_FOLLOWER;
const std::string kConfig = std::string(OMNISLAM_DEPLOY_DIR) + "/transport-loopback-fastdds.yaml";
const std::string kCycloneXml = std::string(OMNISLAM_DEPLOY_DIR) + "/cyclonedds/loopback.xml";

std::string log_path(const std::string& name) {
  return std::string(::testing::TempDir()) + "omnislam_interop_" + name + ".log";
}

void run_pair(const std::string& pub_vendor, const std::string& sub_vendor, int domain,
              const std::vector<std::string>& extra) {
  const std::string tag = pub_vendor + "_to_" + sub_vendor;
  std::vector<std::string> common = {"--config", kConfig, "--domain", std::to_string(domain),
                                     "--count", "4", "--timeout", "60"};
  common.insert(common.end(), extra.begin(), extra.end());
  std::vector<std::string> sub_args = {kProbe, "subscribe", "--dds", sub_vendor};
  sub_args.insert(sub_args.end(), common.begin(), common.end());
  std::vector<std::string> pub_args = {kProbe, "publish", "--dds", pub_vendor};
  pub_args.insert(pub_args.end(), common.begin(), common.end());

  Child sub(sub_args, {}, log_path(tag + "_sub"));
  ASSERT_TRUE(sub.started());
  Child pub(pub_args, {}, log_path(tag + "_pub"));
  ASSERT_TRUE(pub.started());
  const int sub_rc = sub.wait(90s);
  pub.terminate();
  const int pub_rc = pub.wait(20s);
  EXPECT_EQ(sub_rc, 0) << "subscriber (" << sub_vendor << ") output:\n" << sub.output();
  EXPECT_EQ(pub_rc, 0) << "publisher (" << pub_vendor << ") output:\n" << pub.output();
  // The summary names every type with 4/4.
  EXPECT_NE(sub.output().find("OK: 13 types, 0 failed"), std::string::npos) << sub.output();
}

TEST(Interop, FastDdsPublisherToCycloneSubscriberEveryType) {
  run_pair("fastdds", "cyclone", 51, {"--image-bytes", "6000000"});
}

TEST(Interop, CyclonePublisherToFastDdsSubscriberEveryType) {
  run_pair("cyclone", "fastdds", 52, {"--image-bytes", "6000000"});
}

TEST(Interop, PlainCClientFollowsPosesFromFastDds) {
  const int domain = 53;
  Child follower({kFollower, "omnislam/interop/RigPose", "4", "60"},
                 {"CYCLONEDDS_URI=file://" + kCycloneXml, "OMNISLAM_DOMAIN_ID=" + std::to_string(domain)},
                 log_path("c_client"));
  ASSERT_TRUE(follower.started());
  Child pub({kProbe, "publish", "--dds", "fastdds", "--config", kConfig, "--domain",
             std::to_string(domain), "--count", "4", "--timeout", "60", "--types", "RigPose"},
            {}, log_path("c_client_pub"));
  const int rc = follower.wait(90s);
  pub.terminate();
  EXPECT_EQ(pub.wait(20s), 0) << pub.output();
  EXPECT_EQ(rc, 0) << follower.output();
  EXPECT_NE(follower.output().find("4/4 poses as expected, 0 wrong"), std::string::npos)
      << follower.output();
}

}  // namespace
