// wait_for_output (common/core/subprocess.hpp) against children that print a
// known text on a known schedule: the reference is what the shell was told
// to print.
#include <gtest/gtest.h>

#include <filesystem>
#include <regex>
#include <string>

#include "common/core/subprocess.hpp"

namespace omnislam {
namespace {

using namespace std::chrono_literals;

std::string log_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("omnislam_subprocess_" + std::to_string(getpid()) + "_" + name + ".log"))
      .string();
}

TEST(WaitForOutput, ReturnsTheFirstGroupOfALineThatAppearsAfterTheFirstPoll) {
  // The line comes 300 ms after the start, after several polls that saw nothing;
  // it goes to stderr, which Child captures with stdout.
  Child c({"/bin/sh", "-c", "echo starting; sleep 0.3; echo 'listening on port 4321 (tcp)' >&2; sleep 5"}, {},
          log_path("group"));
  ASSERT_TRUE(c.started());
  const auto port = wait_for_output(c, "port ([0-9]+) \\((tcp|udp)\\)", 20s);
  ASSERT_TRUE(port.has_value()) << c.output();
  EXPECT_EQ(*port, "4321");
  c.terminate();
  std::filesystem::remove(log_path("group"));
}

TEST(WaitForOutput, WithoutAGroupReturnsTheWholeMatch) {
  Child c({"/bin/sh", "-c", "echo 'a: 1'; echo 'ready after 12 frames'; sleep 5"}, {}, log_path("whole"));
  ASSERT_TRUE(c.started());
  const auto line = wait_for_output(c, "ready after [0-9]+ frames", 20s);
  ASSERT_TRUE(line.has_value()) << c.output();
  EXPECT_EQ(*line, "ready after 12 frames");
  c.terminate();
  std::filesystem::remove(log_path("whole"));
}

TEST(WaitForOutput, TimeoutWithoutAMatchIsNulloptAndLeavesTheChildRunning) {
  Child c({"/bin/sh", "-c", "echo 'not ready'; sleep 1; echo finished"}, {}, log_path("timeout"));
  ASSERT_TRUE(c.started());
  EXPECT_FALSE(wait_for_output(c, "^ready", 200ms).has_value()) << c.output();
  // Not killed by the timeout: the child ends on its own with exit code 0.
  EXPECT_EQ(c.wait(20s), 0) << c.output();
  EXPECT_NE(c.output().find("finished"), std::string::npos) << c.output();
  std::filesystem::remove(log_path("timeout"));
}

TEST(WaitForOutput, AMalformedPatternIsARegexError) {
  Child c({"/bin/sh", "-c", "echo x"}, {}, log_path("bad"));
  EXPECT_THROW((void)wait_for_output(c, "port ([0-9]+", 1s), std::regex_error);
  EXPECT_EQ(c.wait(20s), 0);
  std::filesystem::remove(log_path("bad"));
}

}  // namespace
}  // namespace omnislam
