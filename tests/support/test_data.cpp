#include "tests/support/test_data.hpp"

#include <cstdlib>
#include <filesystem>
#include <system_error>

namespace omnislam::test {

std::string test_data_dir() {
  const char* env = std::getenv("OMNISLAM_TEST_DATA");
  if (env != nullptr && *env != '\0') return env;
  return OMNISLAM_TEST_DATA_DEFAULT;
}

std::string test_data(const std::string& rel) { return test_data_dir() + "/" + rel; }

std::string missing_test_data() {
  const std::string dir = test_data_dir();
  std::error_code ec;
  if (std::filesystem::is_directory(dir, ec)) return {};
  return "no test data folder " + dir +
         " (set OMNISLAM_TEST_DATA to the folder; README \"Test data\")";
}

bool test_data_required() {
  const char* env = std::getenv("OMNISLAM_REQUIRE_TEST_DATA");
  return env != nullptr && *env != '\0' && std::string(env) != "0";
}

}  // namespace omnislam::test
