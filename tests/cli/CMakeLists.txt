# CLI client room: the `omnislam` executable against publishers of the other vendor.
add_executable(test_cli test_cli.cpp)
target_include_directories(test_cli PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(test_cli PRIVATE OMNISLAM_CLI_EXE="$<TARGET_FILE:omnislam-cli>"
  OMNISLAM_DEPLOY_DIR="${PROJECT_SOURCE_DIR}/deploy")
target_link_libraries(test_cli PRIVATE omnislam_cli_describe omnislam::transport GTest::gtest_main)
add_dependencies(test_cli omnislam-cli)
gtest_discover_tests(test_cli PROPERTIES LABELS multiprocess RUN_SERIAL TRUE TIMEOUT 120)
