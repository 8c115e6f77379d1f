add_executable(test_core test_result.cpp test_subprocess.cpp)
target_include_directories(test_core PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(test_core PRIVATE omnislam::core GTest::gtest_main)
gtest_discover_tests(test_core PROPERTIES LABELS unit)

# Process-wide malloc settings: its own executable (common/core/memory.hpp).
add_executable(test_memory test_memory.cpp)
target_link_libraries(test_memory PRIVATE omnislam::core GTest::gtest_main)
gtest_discover_tests(test_memory PROPERTIES LABELS unit)

# test_subprocess_output: wait_for_output against /bin/sh children (multiprocess: spawns processes).
add_executable(test_subprocess_output test_subprocess_output.cpp)
target_link_libraries(test_subprocess_output PRIVATE omnislam::core GTest::gtest_main)
gtest_discover_tests(test_subprocess_output PROPERTIES LABELS multiprocess TIMEOUT 60)
