# test_optimiser_node: OptimiserNode in-process on synthetic SelectedFeatures
# with ground truth (poses, feedback, keyframes, MapPoints deltas, bad input,
# loss/recovery, recalibration, determinism) and a restarted node continuing
# its predecessor's trajectory from the state file (test_resume.cpp).
# test_optimiser_service: omnislam-pose-optimiser over DDS == OptimiserNode
# in-process, feedback before pose (domains 120-122).
if(OMNISLAM_WITH_DDS)
  add_executable(test_optimiser_node test_node.cpp test_resume.cpp)
  target_include_directories(test_optimiser_node PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(test_optimiser_node PRIVATE omnislam::optimiser_node fmt::fmt GTest::gtest_main)
  gtest_discover_tests(test_optimiser_node PROPERTIES LABELS unit)
endif()

if(OMNISLAM_WITH_DDS)
  find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
  add_executable(test_optimiser_service test_service.cpp)
  target_include_directories(test_optimiser_service PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(test_optimiser_service PRIVATE
    OMNISLAM_DEPLOY_DIR="${PROJECT_SOURCE_DIR}/deploy"
    OMNISLAM_OPTIMISER_SERVICE="$<TARGET_FILE:omnislam-pose-optimiser>"
    OMNISLAM_REPLAYER="$<TARGET_FILE:omnislam-sensor-replayer>")
  target_link_libraries(test_optimiser_service PRIVATE omnislam::optimiser_node omnislam::transport omnislam::camera
                        GTest::gtest_main ${OpenCV_LIBS})
  add_dependencies(test_optimiser_service omnislam-pose-optimiser omnislam-sensor-replayer)
  gtest_discover_tests(test_optimiser_service PROPERTIES LABELS multiprocess RUN_SERIAL TRUE TIMEOUT 300)
endif()
