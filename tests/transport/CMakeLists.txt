# Transport room: CDR, QoS/config, in-process round trips over both backends,
# and multi-process cross-vendor tests (label `multiprocess`).
set(OMNISLAM_DEPLOY_DIR ${PROJECT_SOURCE_DIR}/deploy)

add_executable(test_cdr test_cdr.cpp)
target_include_directories(test_cdr PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(test_cdr PRIVATE omnislam::msg GTest::gtest_main)
gtest_discover_tests(test_cdr PROPERTIES LABELS unit)

add_executable(test_transport test_transport.cpp)
target_include_directories(test_transport PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(test_transport PRIVATE OMNISLAM_DEPLOY_DIR="${OMNISLAM_DEPLOY_DIR}")
target_link_libraries(test_transport PRIVATE omnislam::transport CLI11::CLI11 GTest::gtest_main)
# One process holding both vendors' participants: run its cases serially.
gtest_discover_tests(test_transport PROPERTIES LABELS dds RUN_SERIAL TRUE TIMEOUT 120)

add_executable(test_interop test_interop.cpp)
target_include_directories(test_interop PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(test_interop PRIVATE
  OMNISLAM_DEPLOY_DIR="${OMNISLAM_DEPLOY_DIR}"
  OMNISLAM_PROBE="$<TARGET_FILE:omnislam-dds-probe>"
  OMNISLAM_POSE_FOLLOWER="$<TARGET_FILE:omnislam-pose-follower>")
target_link_libraries(test_interop PRIVATE GTest::gtest_main)
add_dependencies(test_interop omnislam-dds-probe omnislam-pose-follower)
gtest_discover_tests(test_interop PROPERTIES LABELS multiprocess RUN_SERIAL TRUE TIMEOUT 180)

add_executable(test_validate test_validate.cpp)
target_include_directories(test_validate PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(test_validate PRIVATE omnislam::msg GTest::gtest_main)
gtest_discover_tests(test_validate PROPERTIES LABELS unit)

add_executable(test_rig_calibration test_rig_calibration.cpp)
target_include_directories(test_rig_calibration PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(test_rig_calibration PRIVATE omnislam::test_data)
target_link_libraries(test_rig_calibration PRIVATE omnislam::msg_rig GTest::gtest_main)
gtest_discover_tests(test_rig_calibration PROPERTIES LABELS unit)

add_executable(test_service test_service.cpp)
target_include_directories(test_service PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(test_service PRIVATE OMNISLAM_DEPLOY_DIR="${OMNISLAM_DEPLOY_DIR}")
target_link_libraries(test_service PRIVATE omnislam::transport GTest::gtest_main)
# The stop-flag case raises SIGTERM in the process: one case per process is
# what gtest_discover_tests gives; RUN_SERIAL keeps domain 42 to one user.
gtest_discover_tests(test_service PROPERTIES LABELS dds RUN_SERIAL TRUE TIMEOUT 60)

# A service that lives a moment is seen by a Health reader started with it
# (issue #18): a helper service process and an in-process reader, both vendors.
add_executable(omnislam-test-short-lived-service short_lived_service.cpp)
target_include_directories(omnislam-test-short-lived-service PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(omnislam-test-short-lived-service PRIVATE omnislam::transport CLI11::CLI11)
add_executable(test_short_lived test_short_lived.cpp)
target_include_directories(test_short_lived PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(test_short_lived PRIVATE
  OMNISLAM_DEPLOY_DIR="${OMNISLAM_DEPLOY_DIR}"
  OMNISLAM_SHORT_LIVED_SERVICE="$<TARGET_FILE:omnislam-test-short-lived-service>")
target_link_libraries(test_short_lived PRIVATE omnislam::transport GTest::gtest_main)
add_dependencies(test_short_lived omnislam-test-short-lived-service)
gtest_discover_tests(test_short_lived PROPERTIES LABELS multiprocess TIMEOUT 120)
