# The test data folder, resolved in one place (test_data.hpp): the library
# for tests and benchmarks, and a tool printing it for the CTest scripts.
add_library(omnislam_test_data STATIC test_data.cpp)
add_library(omnislam::test_data ALIAS omnislam_test_data)
target_include_directories(omnislam_test_data PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(omnislam_test_data PRIVATE
  OMNISLAM_TEST_DATA_DEFAULT="${OMNISLAM_TEST_DATA_DEFAULT}")

add_executable(omnislam-test-data-dir test_data_tool.cpp)
target_link_libraries(omnislam-test-data-dir PRIVATE omnislam::test_data)
