# test_optimiser_node: OptimiserNode in-process on synthetic SelectedFeatures
# with ground truth (poses, feedback, keyframes, MapPoints deltas, bad input,
# loss/recovery, recalibration, determinism).
# test_optimiser_service: omnislam-pose-optimiser over DDS == OptimiserNode
# in-process, feedback before pose (domains 120-122).
if(OMNISLAM_WITH_DDS)
  add_executable(test_optimiser_node test_node.cpp)
  target_include_directories(test_optimiser_node PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(test_optimiser_node PRIVATE omnislam::optimiser_node fmt::fmt GTest::gtest_main)
  gtest_discover_tests(test_optimiser_node PROPERTIES LABELS unit)
endif()
