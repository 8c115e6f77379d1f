// omnislam-test-data-dir: prints the test data folder (tests/support/test_data.hpp)
// for the CTest scripts, which cannot call the C++ helper.
//   exit 0: prints the folder
//   exit 2: the folder is missing, OMNISLAM_REQUIRE_TEST_DATA is set (message on stderr)
//   exit 3: the folder is missing (the skip line on stdout)
#include <iostream>

#include "tests/support/test_data.hpp"

int main() {
  const std::string missing = omnislam::test::missing_test_data();
  if (missing.empty()) {
    std::cout << omnislam::test::test_data_dir() << "\n";
    return 0;
  }
  if (omnislam::test::test_data_required()) {
    std::cerr << omnislam::test::kTestDataRequired << missing << "; OMNISLAM_REQUIRE_TEST_DATA is set\n";
    return 2;
  }
  std::cout << omnislam::test::kTestDataSkipped << missing << "\n";
  return 3;
}
