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

# The feature budget vs all features over the in-process pipeline (issue [G]):
# a CI-sized case (label unit) and the issue's B = 600 at half resolution (label long).
add_executable(test_budget_accuracy test_budget_accuracy.cpp)
target_include_directories(test_budget_accuracy PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(test_budget_accuracy PRIVATE OMNISLAM_DEPLOY_DIR="${PROJECT_SOURCE_DIR}/deploy"
  OMNISLAM_SIMULATE="$<TARGET_FILE:omnislam-simulate>")
target_link_libraries(test_budget_accuracy PRIVATE omnislam::pipeline omnislam::eval omnislam::mcap GTest::gtest_main)
add_dependencies(test_budget_accuracy omnislam-simulate)
gtest_discover_tests(test_budget_accuracy PROPERTIES LABELS unit TIMEOUT 600)
add_executable(test_budget_accuracy_long test_budget_accuracy.cpp)
target_include_directories(test_budget_accuracy_long PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(test_budget_accuracy_long PRIVATE OMNISLAM_DEPLOY_DIR="${PROJECT_SOURCE_DIR}/deploy"
  OMNISLAM_SIMULATE="$<TARGET_FILE:omnislam-simulate>" OMNISLAM_BUDGET_LONG=1)
target_link_libraries(test_budget_accuracy_long PRIVATE omnislam::pipeline omnislam::eval omnislam::mcap GTest::gtest_main)
add_dependencies(test_budget_accuracy_long omnislam-simulate)
gtest_discover_tests(test_budget_accuracy_long TEST_PREFIX long. PROPERTIES LABELS long TIMEOUT 3600)
