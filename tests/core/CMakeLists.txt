add_executable(test_core test_result.cpp)
target_link_libraries(test_core PRIVATE omnislam::core GTest::gtest_main)
gtest_discover_tests(test_core PROPERTIES LABELS unit)
