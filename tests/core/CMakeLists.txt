add_executable(test_core test_result.cpp)
target_link_libraries(test_core PRIVATE omnislam::core GTest::gtest_main)
gtest_discover_tests(test_core PROPERTIES LABELS unit)

# Process-wide malloc settings: its own executable (common/core/memory.hpp).
add_executable(test_memory test_memory.cpp)
target_link_libraries(test_memory PRIVATE omnislam::core GTest::gtest_main)
gtest_discover_tests(test_memory PROPERTIES LABELS unit)
