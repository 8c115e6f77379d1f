# One test executable per room, all registered with CTest.
# Labels: `unit` (fast, in-process, no network), `dds` (in-process DDS over
# loopback), `multiprocess` (spawns processes), `long` (full-resolution or
# soak runs; excluded from the CI set). Tests that read the real-sensor data
# folder start with OMNISLAM_NEEDS_TEST_DATA() (support/test_data.hpp).

# The test data setting (OMNISLAM_TEST_DATA, OMNISLAM_REQUIRE_TEST_DATA; README
# "Test data"): a real-data test skips on a missing folder and fails when the
# folder is required.
add_test(NAME test_data_setting
  COMMAND ${CMAKE_COMMAND}
    -DTEST_BIN=$<TARGET_FILE:test_eval>
    -DFILTER=EvoPublished.Fr2DeskApeSe3
    -DTOOL=$<TARGET_FILE:omnislam-test-data-dir>
    -DWORK=${CMAKE_CURRENT_BINARY_DIR}/test_data_setting
    -P ${CMAKE_CURRENT_SOURCE_DIR}/support/check_test_data_setting.cmake)
set_tests_properties(test_data_setting PROPERTIES LABELS unit)

add_subdirectory(core)
add_subdirectory(camera)
add_subdirectory(calib)
add_subdirectory(eval)
add_subdirectory(mcap)
add_subdirectory(estimation)
add_subdirectory(tracking)
add_subdirectory(image)
if(OMNISLAM_WITH_DDS)
  add_subdirectory(transport)
  add_subdirectory(dataset)
  add_subdirectory(replay)
  add_subdirectory(launch)
  add_subdirectory(cli)
  add_subdirectory(deploy)
  add_subdirectory(tools)
  add_subdirectory(integration)
  add_subdirectory(robustness)
  add_subdirectory(faults)
  add_subdirectory(dropout)
  add_subdirectory(security)
  add_subdirectory(live_view)
  add_subdirectory(ros2)
endif()
add_subdirectory(sim)
add_subdirectory(depth)
add_subdirectory(budget)
add_subdirectory(optimiser)
