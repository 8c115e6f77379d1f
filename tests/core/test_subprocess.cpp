// Child (common/core/subprocess.hpp): a child whose log folder is missing
// does not start and says so naming the folder; waiting for it neither
// reports success nor waits for (or reaps) another child of this process.
// The control: the same child with an existing folder runs and exits 0.
// A child killed by a signal names it (term_signal).
#include <gtest/gtest.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <string>

#include "common/core/subprocess.hpp"

using omnislam::Child;
using namespace std::chrono_literals;

namespace {

std::filesystem::path scratch() {
  const auto dir = std::filesystem::path(::testing::TempDir()) / "omnislam_test_subprocess";
  std::filesystem::create_directories(dir);
  return dir;
}

TEST(Child, RunsAndCapturesItsOutputWhenItsLogFolderExists) {
  Child c({"/bin/sh", "-c", "echo captured; exit 0"}, {}, (scratch() / "ok.log").string());
  ASSERT_TRUE(c.started()) << c.error();
  EXPECT_TRUE(c.error().empty());
  EXPECT_EQ(c.wait(20s), 0);
  EXPECT_EQ(c.output(), "captured\n");
}

TEST(Child, AMissingLogFolderFailsClearlyNamingTheFolder) {
  const auto missing = scratch() / "no_such_folder" / "deeper";
  std::filesystem::remove_all(scratch() / "no_such_folder");
  // Another child of this process, still running when the failed one is waited for.
  Child other({"/bin/sh", "-c", "sleep 0.3; exit 3"}, {}, (scratch() / "other.log").string());
  ASSERT_TRUE(other.started()) << other.error();

  Child c({"/bin/sh", "-c", "exit 0"}, {}, (missing / "child.log").string());
  EXPECT_FALSE(c.started());
  EXPECT_LE(c.pid(), 0);
  EXPECT_NE(c.error().find(missing.string()), std::string::npos) << c.error();
  EXPECT_NE(c.error().find("does not exist"), std::string::npos) << c.error();
  EXPECT_EQ(c.wait(5s), Child::kNotStarted);
  EXPECT_EQ(c.output(), c.error());
  c.terminate();  // nothing to signal

  // The other child was neither reaped nor killed by the failed one's wait.
  EXPECT_EQ(other.wait(20s), 3);
}

TEST(Child, AMissingProgramFailsNamingTheProgram) {
  Child c({"/nonexistent/omnislam-no-such-program"}, {}, (scratch() / "noprog.log").string());
  EXPECT_FALSE(c.started());
  EXPECT_NE(c.error().find("/nonexistent/omnislam-no-such-program"), std::string::npos) << c.error();
  EXPECT_EQ(c.wait(5s), Child::kNotStarted);
}

TEST(Child, NamesTheSignalThatEndedIt) {
  // The shell kills itself: the kernel's own report (wait status) is the reference.
  Child segv({"/bin/sh", "-c", "kill -SEGV $$"}, {}, (scratch() / "segv.log").string());
  ASSERT_TRUE(segv.started()) << segv.error();
  EXPECT_EQ(segv.wait(20s), -2);
  EXPECT_EQ(segv.term_signal(), SIGSEGV);
  // Controls: an exit and a kill by wait()'s timeout name no signal.
  Child exits({"/bin/sh", "-c", "exit 3"}, {}, (scratch() / "exit3.log").string());
  EXPECT_EQ(exits.wait(20s), 3);
  EXPECT_EQ(exits.term_signal(), 0);
  Child slow({"/bin/sleep", "30"}, {}, (scratch() / "slow.log").string());
  EXPECT_EQ(slow.wait(100ms), -1);
  EXPECT_EQ(slow.term_signal(), 0);
}

}  // namespace
