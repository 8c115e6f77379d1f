# Faults (issue #18, docs/robustness.md "Faults"): kill -9 of each service of
# a live pipeline (deploy/launch/realtime.yaml) in turn; the recovery times
# and frames lost are printed. Label `integration` (whole pipeline, ~1 min
# per test); CTest names faults.<Suite>.<Test> (ctest -R '^faults[.]').
add_executable(test_faults test_kill_services.cpp)
target_include_directories(test_faults PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(test_faults PRIVATE
  OMNISLAM_DEPLOY_DIR="${PROJECT_SOURCE_DIR}/deploy"
  OMNISLAM_LAUNCH="$<TARGET_FILE:omnislam-launch>"
  OMNISLAM_SIMULATE="$<TARGET_FILE:omnislam-simulate>")
target_link_libraries(test_faults PRIVATE omnislam::pipeline omnislam::transport omnislam::mcap GTest::gtest_main)
add_dependencies(test_faults omnislam-launch omnislam-simulate omnislam-bin-links
  omnislam-sensor-replayer omnislam-tracker omnislam-depth-registration omnislam-budget-manager
  omnislam-pose-optimiser omnislam-record)
gtest_discover_tests(test_faults TEST_PREFIX "faults." PROPERTIES LABELS integration RUN_SERIAL TRUE TIMEOUT 600)
