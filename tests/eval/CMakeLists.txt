# test_eval: readers, association, alignment, metrics, plots, and the whole
# evaluation on the shared KITTI / TUM trajectories against an independent
# reference implementation (and evo's published figures).
add_executable(test_eval
  test_trajectory_io.cpp
  test_align.cpp
  test_metrics.cpp
  test_reference_data.cpp
  test_plot.cpp)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
target_link_libraries(test_eval PRIVATE omnislam::eval GTest::gtest_main ${OpenCV_LIBS})
target_link_libraries(test_eval PRIVATE omnislam::test_data)
gtest_discover_tests(test_eval PROPERTIES LABELS unit)

# The command-line tool end to end: runs omnislam-evaluate on the shared KITTI
# files and checks its JSON against evo's published figures (and that bad
# input fails with a message naming the file).
add_test(NAME eval_cli
  COMMAND ${CMAKE_COMMAND}
    -DEVALUATE=$<TARGET_FILE:omnislam-evaluate>
    -DDATA_DIR_TOOL=$<TARGET_FILE:omnislam-test-data-dir>
    -DWORK=${CMAKE_CURRENT_BINARY_DIR}/cli
    -P ${CMAKE_CURRENT_SOURCE_DIR}/check_cli.cmake)
# Reported skipped when the test data folder is missing (tests/support/test_data.hpp).
set_tests_properties(eval_cli PROPERTIES LABELS unit
  SKIP_REGULAR_EXPRESSION "real-data test not run: ")

if(OMNISLAM_WITH_DDS)
  # test_eval_mcap: trajectories from our MCAP recordings (RigPose).
  add_executable(test_eval_mcap test_mcap_poses.cpp)
  target_include_directories(test_eval_mcap PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(test_eval_mcap PRIVATE omnislam::eval_mcap omnislam::dataset omnislam::msg_rig GTest::gtest_main)
  gtest_discover_tests(test_eval_mcap PROPERTIES LABELS unit)
endif()
