# Security room: DDS Security (docs/security.md). The pipeline launched
# secured vs plain vs in-process, outsiders, forged permissions, bad
# certificates, secured cross-vendor exchange. Security folders are made at
# test time by tools/security-init into this build folder; domains 200-219.
# Run them apart: ctest --test-dir build -R "^security[.]"
add_executable(test_security_pose_writer pose_writer.cpp)
target_include_directories(test_security_pose_writer PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(test_security_pose_writer PRIVATE omnislam::transport CLI11::CLI11)

add_executable(test_security test_security.cpp)
target_include_directories(test_security PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(test_security PRIVATE
  OMNISLAM_DEPLOY_DIR="${PROJECT_SOURCE_DIR}/deploy"
  OMNISLAM_SECURITY_INIT="${PROJECT_SOURCE_DIR}/tools/security-init"
  OMNISLAM_SECURITY_WORK="${CMAKE_CURRENT_BINARY_DIR}/work"
  OMNISLAM_LAUNCH="$<TARGET_FILE:omnislam-launch>"
  OMNISLAM_TRACKER="$<TARGET_FILE:omnislam-tracker>"
  OMNISLAM_POSE_WRITER="$<TARGET_FILE:test_security_pose_writer>"
  OMNISLAM_SIMULATE="$<TARGET_FILE:omnislam-simulate>")
target_link_libraries(test_security PRIVATE omnislam::pipeline omnislam::transport omnislam::mcap GTest::gtest_main)
add_dependencies(test_security test_security_pose_writer omnislam-launch omnislam-simulate omnislam-bin-links
  omnislam-sensor-replayer omnislam-tracker omnislam-depth-registration omnislam-budget-manager
  omnislam-pose-optimiser omnislam-record)
gtest_discover_tests(test_security TEST_PREFIX "security." PROPERTIES LABELS integration RUN_SERIAL TRUE TIMEOUT 300)
