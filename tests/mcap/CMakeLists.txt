# MCAP room: our writer/reader (unit), and the independent npm validator.
add_executable(test_mcap test_mcap_format.cpp)
target_include_directories(test_mcap PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(test_mcap PRIVATE omnislam::mcap GTest::gtest_main)
gtest_discover_tests(test_mcap PROPERTIES LABELS unit)
