# Service-level integration tests (label `integration`): the whole pipeline
# launched as processes over DDS vs the in-process reference; a C client;
# a killed service; services split across two network namespaces.
#   ctest --test-dir build -L integration
add_executable(test_integration test_pipeline_services.cpp test_multihost_pipeline.cpp)
target_include_directories(test_integration PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(test_integration PRIVATE
  OMNISLAM_DEPLOY_DIR="${PROJECT_SOURCE_DIR}/deploy"
  OMNISLAM_LAUNCH="$<TARGET_FILE:omnislam-launch>"
  OMNISLAM_SIMULATE="$<TARGET_FILE:omnislam-simulate>"
  OMNISLAM_POSE_FOLLOWER="$<TARGET_FILE:omnislam-pose-follower>")
target_link_libraries(test_integration PRIVATE omnislam::pipeline omnislam::transport omnislam::mcap GTest::gtest_main)
add_dependencies(test_integration omnislam-launch omnislam-simulate omnislam-pose-follower omnislam-bin-links
  omnislam-sensor-replayer omnislam-tracker omnislam-depth-registration omnislam-budget-manager
  omnislam-pose-optimiser omnislam-record)
gtest_discover_tests(test_integration PROPERTIES LABELS integration RUN_SERIAL TRUE TIMEOUT 900)
