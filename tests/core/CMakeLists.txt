add_executable(test_core test_result.cpp test_subprocess.cpp)
target_include_directories(test_core PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(test_core PRIVATE omnislam::core GTest::gtest_main)
gtest_discover_tests(test_core PROPERTIES LABELS unit)
