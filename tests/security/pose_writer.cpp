// test_security_pose_writer: publishes RigPose samples with frame_seq
// FIRST..FIRST+COUNT-1 on omnislam/rig/pose (one participant per process, as
// every service runs: Cyclone 0.10 applies one security configuration per
// domain in a process). For tests/security only.
//   test_security_pose_writer --first F --count N [--match-wait-s S] [transport options]
// Exit 0 after publishing, 3 when the writer cannot be created (message on stderr), 2 on other errors.
#include <chrono>
#include <iostream>
#include <thread>

#include <CLI/CLI.hpp>

#include "common/transport/cli_options.hpp"
#include "common/transport/topics.hpp"
#include "common/transport/typed.hpp"

using namespace omnislam;

int main(int argc, char** argv) {
  CLI::App app("test_security_pose_writer: publishes numbered RigPose samples (tests/security)");
  std::uint64_t first = 1;
  int count = 60;
  double match_wait_s = 10;
  std::string name = "pose_optimiser";
  transport::TransportCli tcli;
  app.add_option("--first", first, "frame_seq of the first sample");
  app.add_option("--count", count, "samples, one every 20 ms");
  app.add_option("--match-wait-s", match_wait_s, "wait at most this long for a reader before publishing");
  app.add_option("--name", name, "participant name (its identity in the security folder)");
  transport::add_transport_options(app, tcli);
  CLI11_PARSE(app, argc, argv);
  auto cfg = transport::resolve_transport(tcli);
  if (!cfg) { std::cerr << cfg.message() << "\n"; return 2; }
  cfg->participant_name = name;
  auto part = transport::create_participant(*cfg);
  if (!part) { std::cerr << part.message() << "\n"; return 2; }
  auto pub = transport::Publisher<msg::RigPose>::create(**part, topics::kRigPose, "state");
  if (!pub) { std::cerr << pub.message() << "\n"; return 3; }
  const bool matched = (*pub)->wait_for_readers(1, std::chrono::milliseconds(static_cast<int>(match_wait_s * 1000)));
  for (int i = 0; i < count; ++i) {
    msg::RigPose p;
    p.trace().frame_seq(first + static_cast<std::uint64_t>(i));
    p.trace().exposure_ns(static_cast<std::int64_t>(first + static_cast<std::uint64_t>(i)) * 100'000'000);
    if (auto s = (*pub)->publish(p); !s) { std::cerr << s.message() << "\n"; return 2; }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  (void)(*pub)->wait_for_acks(std::chrono::seconds(2));
  std::cout << "published " << count << " poses from frame " << first << (matched ? "" : " (no reader matched)") << "\n";
  return 0;
}
