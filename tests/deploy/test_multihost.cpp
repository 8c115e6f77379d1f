// The multi-host deployment path on one machine: two network namespaces
// (the "sensor" and the "compute" vehicle computers) joined by a veth pair,
// each process using the shipped per-host DDS files (deploy/multihost/).
// Every contract type crosses, both directions, both vendor pairings, with
// 6 MB images. Where namespaces cannot be created the test says why and is
// reported as skipped, not passed.
#include <gtest/gtest.h>

#include <filesystem>

#include "common/core/subprocess.hpp"
#include "tests/deploy/netns.hpp"

using namespace omnislam;
using namespace std::chrono_literals;

namespace {

const std::string kMultihost = std::string(OMNISLAM_DEPLOY_DIR) + "/multihost/";

struct Side {
  const char* host;    // sensor | compute
  const char* vendor;  // fastdds | cyclone
};

void run_pair(const fixtures::NetnsPair& ns, Side pub, Side sub, const std::string& types, const std::string& image_bytes) {
  const std::string tmp = std::filesystem::temp_directory_path().string() + "/omnislam_multihost_" +
                          std::to_string(getpid()) + "_" + pub.vendor + "_" + sub.vendor;
  auto args = [&](Side s, const char* mode) {
    std::vector<std::string> a = {OMNISLAM_PROBE, mode, "--config",
                                  kMultihost + "transport-" + s.host + "-host-" + s.vendor + ".yaml",
                                  "--domain", "3", "--count", "3", "--timeout", "60", "--image-bytes", image_bytes};
    if (!types.empty()) {
      a.push_back("--types");
      a.push_back(types);
    }
    return a;
  };
  // The sensor host is namespace a (198.18.0.1), the compute host b (198.18.0.2).
  auto place = [&](Side s, std::vector<std::string> cmd) {
    return std::string(s.host) == "sensor" ? ns.in_a(std::move(cmd)) : ns.in_b(std::move(cmd));
  };
  Child subscriber(place(sub, args(sub, "subscribe")), {}, tmp + "_sub.txt");
  Child publisher(place(pub, args(pub, "publish")), {}, tmp + "_pub.txt");
  const int sub_code = subscriber.wait(120s);
  publisher.terminate();  // it serves late joiners until told to stop
  const int pub_code = publisher.wait(20s);
  EXPECT_EQ(sub_code, 0) << pub.host << "/" << pub.vendor << " -> " << sub.host << "/" << sub.vendor
                         << "\nsubscriber:\n" << subscriber.output() << "\npublisher:\n" << publisher.output();
  EXPECT_EQ(pub_code, 0) << publisher.output();
  std::filesystem::remove(tmp + "_sub.txt");
  std::filesystem::remove(tmp + "_pub.txt");
}

}  // namespace

TEST(MultiHost, EveryTypeCrossesBetweenTwoNamespacesBothWaysAndVendors) {
  fixtures::NetnsPair ns;
  if (!ns.ok()) GTEST_SKIP() << "cannot create network namespaces here (needs root / CAP_NET_ADMIN): " << ns.error();
  run_pair(ns, {"sensor", "fastdds"}, {"compute", "cyclone"}, "", "6000000");
  run_pair(ns, {"compute", "cyclone"}, {"sensor", "fastdds"}, "", "6000000");
  run_pair(ns, {"sensor", "fastdds"}, {"compute", "fastdds"}, "", "6000000");
  run_pair(ns, {"compute", "cyclone"}, {"sensor", "cyclone"}, "", "6000000");
}

TEST(MultiHost, NamespacesAreIsolatedApartFromTheVethLink) {
  // The negative control: with the single-host loopback configs the two
  // "hosts" must not see each other (each namespace has its own lo), so the
  // positive test above is about the link and the per-host files.
  fixtures::NetnsPair ns;
  if (!ns.ok()) GTEST_SKIP() << "cannot create network namespaces here (needs root / CAP_NET_ADMIN): " << ns.error();
  const std::string tmp = std::filesystem::temp_directory_path().string() + "/omnislam_multihost_iso_" +
                          std::to_string(getpid());
  const std::string deploy = OMNISLAM_DEPLOY_DIR;
  Child subscriber(ns.in_b({OMNISLAM_PROBE, "subscribe", "--config", deploy + "/transport-loopback-cyclone.yaml",
                            "--domain", "3", "--count", "1", "--timeout", "5", "--types", "RigPose"}),
                   {}, tmp + "_sub.txt");
  Child publisher(ns.in_a({OMNISLAM_PROBE, "publish", "--config", deploy + "/transport-loopback-fastdds.yaml",
                           "--domain", "3", "--count", "1", "--timeout", "8", "--types", "RigPose"}),
                  {}, tmp + "_pub.txt");
  EXPECT_EQ(subscriber.wait(30s), 1) << subscriber.output();
  EXPECT_NE(subscriber.output().find("RigPose            0/1  FAILED"), std::string::npos) << subscriber.output();
  publisher.terminate();
  publisher.wait(20s);
  std::filesystem::remove(tmp + "_sub.txt");
  std::filesystem::remove(tmp + "_pub.txt");
}
