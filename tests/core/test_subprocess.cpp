// Child (common/core/subprocess.hpp): a child whose log folder is missing
// does not start and says so naming the folder; waiting for it neither
// reports success nor waits for (or reaps) another child of this process.
// The control: the same child with an existing folder runs and exits 0.
#include <gtest/gtest.h>

#include <chrono>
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

}  // namespace
