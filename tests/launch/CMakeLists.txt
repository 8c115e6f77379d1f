# Launcher room: launch files and the supervisor with real child processes.
add_executable(test_launch test_launch.cpp)
target_include_directories(test_launch PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(test_launch PRIVATE OMNISLAM_LAUNCH_EXE="$<TARGET_FILE:omnislam-launch>"
  OMNISLAM_DEPLOY_DIR="${PROJECT_SOURCE_DIR}/deploy")
target_link_libraries(test_launch PRIVATE omnislam_launch omnislam::msg_rig omnislam::dataset GTest::gtest_main)
add_dependencies(test_launch omnislam-launch)
gtest_discover_tests(test_launch PROPERTIES LABELS multiprocess TIMEOUT 60)
