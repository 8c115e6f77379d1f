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

# The default profile and the network profile with the whole pipeline
# launched (label integration): our CLI with no options, and a plain C
# Cyclone client with vendor defaults (network namespaces: needs root; fails
# naming the requirement where it cannot create them).
add_executable(test_profiles test_profiles.cpp)
target_include_directories(test_profiles PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(test_profiles PRIVATE
  OMNISLAM_DEPLOY_DIR="${PROJECT_SOURCE_DIR}/deploy"
  OMNISLAM_LAUNCH="$<TARGET_FILE:omnislam-launch>"
  OMNISLAM_CLI="$<TARGET_FILE:omnislam-cli>"
  OMNISLAM_SIMULATE="$<TARGET_FILE:omnislam-simulate>"
  OMNISLAM_POSE_FOLLOWER="$<TARGET_FILE:omnislam-pose-follower>"
  OMNISLAM_PROBE="$<TARGET_FILE:omnislam-dds-probe>")
target_link_libraries(test_profiles PRIVATE omnislam::pipeline omnislam::transport omnislam::mcap GTest::gtest_main)
add_dependencies(test_profiles omnislam-launch omnislam-cli omnislam-simulate omnislam-pose-follower omnislam-dds-probe
  omnislam-bin-links
  omnislam-sensor-replayer omnislam-tracker omnislam-depth-registration omnislam-budget-manager
  omnislam-pose-optimiser omnislam-record)
gtest_discover_tests(test_profiles PROPERTIES LABELS integration RUN_SERIAL TRUE TIMEOUT 900)
