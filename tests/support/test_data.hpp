// The real-sensor test data folder (README "Test data"): one place that
// resolves it, for every test and benchmark that reads real data.
//
//   OMNISLAM_TEST_DATA           environment: the folder (default: the
//                                build's <source dir>/../shared/data)
//   OMNISLAM_REQUIRE_TEST_DATA=1 environment: a missing folder is a failure,
//                                not a skip (.ci/run sets it)
//
// A test that reads the folder starts with OMNISLAM_NEEDS_TEST_DATA(): when
// the folder is absent it is reported skipped with one line naming it (or
// fails, when required). A folder that is present but lacks a file is a
// failure of the test, never a skip.
#pragma once

#include <string>

namespace omnislam::test {

/// The folder: $OMNISLAM_TEST_DATA when set and non-empty, else the default.
std::string test_data_dir();
/// `rel` inside the folder.
std::string test_data(const std::string& rel);
/// Empty when the folder exists; else one line naming the missing folder and
/// the setting ("no test data folder DIR (set OMNISLAM_TEST_DATA ...)").
std::string missing_test_data();
/// $OMNISLAM_REQUIRE_TEST_DATA is set and neither empty nor "0".
bool test_data_required();

/// Starts the line of a skipped real-data test (tools/run-tests counts it;
/// CTest scripts use it as SKIP_REGULAR_EXPRESSION). A required folder's
/// failure says "required test data missing: ..." instead.
inline constexpr const char* kTestDataSkipped = "real-data test not run: ";
inline constexpr const char* kTestDataRequired = "required test data missing: ";

}  // namespace omnislam::test

/// First statement of a test (or fixture SetUp) that reads the data folder.
#define OMNISLAM_NEEDS_TEST_DATA()                                                   \
  do {                                                                               \
    const std::string omnislam_missing_ = ::omnislam::test::missing_test_data();     \
    if (!omnislam_missing_.empty()) {                                                \
      if (::omnislam::test::test_data_required())                                    \
        FAIL() << ::omnislam::test::kTestDataRequired << omnislam_missing_           \
               << "; OMNISLAM_REQUIRE_TEST_DATA is set";                             \
      GTEST_SKIP() << ::omnislam::test::kTestDataSkipped << omnislam_missing_;       \
    }                                                                                \
  } while (0)
