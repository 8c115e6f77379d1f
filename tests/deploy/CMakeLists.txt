# Deployment room: the multi-host DDS files of deploy/multihost/ between two
# network namespaces (needs root; reported as skipped where impossible).
add_executable(test_multihost test_multihost.cpp)
target_include_directories(test_multihost PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(test_multihost PRIVATE
  OMNISLAM_DEPLOY_DIR="${PROJECT_SOURCE_DIR}/deploy"
  OMNISLAM_PROBE="$<TARGET_FILE:omnislam-dds-probe>")
target_link_libraries(test_multihost PRIVATE GTest::gtest_main)
add_dependencies(test_multihost omnislam-dds-probe)
gtest_discover_tests(test_multihost PROPERTIES LABELS multiprocess RUN_SERIAL TRUE TIMEOUT 400)
