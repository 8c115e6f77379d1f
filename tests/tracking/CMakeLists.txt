# test_tracking: bearing RANSAC (closed forms, injected outliers), config,
# quota selection, the tracker on real images (Theta S, nuScenes) and on
# exact synthetic rotations, bad images, simulated sequences against GT.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)

add_executable(test_tracking
  test_bearing_ransac.cpp
  test_config_select.cpp
  test_tracker.cpp
  test_sim_sequences.cpp
  test_exposure.cpp
  test_flow_prior.cpp
  test_anchor.cpp)
target_include_directories(test_tracking PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(test_tracking PRIVATE omnislam::test_data)
target_compile_definitions(test_tracking PRIVATE OMNISLAM_DOCS_DIR="${PROJECT_SOURCE_DIR}/docs"
                          OMNISLAM_DEPLOY_DIR="${PROJECT_SOURCE_DIR}/deploy")
target_link_libraries(test_tracking PRIVATE omnislam::tracking omnislam::sim nlohmann_json::nlohmann_json
                      GTest::gtest_main ${OpenCV_LIBS})
gtest_discover_tests(test_tracking PROPERTIES LABELS unit)

# The simulator sequences at full size (excluded from CI).
add_executable(test_tracking_long test_sim_sequences.cpp)
target_include_directories(test_tracking_long PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(test_tracking_long PRIVATE OMNISLAM_LONG=1)
target_link_libraries(test_tracking_long PRIVATE omnislam::tracking omnislam::sim GTest::gtest_main ${OpenCV_LIBS})
gtest_discover_tests(test_tracking_long TEST_PREFIX long. PROPERTIES LABELS long TIMEOUT 1800)

if(OMNISLAM_WITH_DDS)
  # test_tracker_shell: image decoding and FeatureSet conversion of the service.
  add_executable(test_tracker_shell test_tracker_shell.cpp)
  target_include_directories(test_tracker_shell PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(test_tracker_shell PRIVATE omnislam::test_data)
  target_link_libraries(test_tracker_shell PRIVATE omnislam::tracker_shell nlohmann_json::nlohmann_json
                        GTest::gtest_main ${OpenCV_LIBS})
  gtest_discover_tests(test_tracker_shell PROPERTIES LABELS unit)

  # test_tracker_service: omnislam-tracker in its own process == in-process Tracker.
  add_executable(test_tracker_service test_tracker_service.cpp)
  target_include_directories(test_tracker_service PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(test_tracker_service PRIVATE omnislam::test_data)
  target_compile_definitions(test_tracker_service PRIVATE
    OMNISLAM_DEPLOY_DIR="${PROJECT_SOURCE_DIR}/deploy"
    OMNISLAM_TRACKER="$<TARGET_FILE:omnislam-tracker>")
  target_link_libraries(test_tracker_service PRIVATE omnislam::tracker_shell omnislam::transport
                        nlohmann_json::nlohmann_json GTest::gtest_main ${OpenCV_LIBS})
  add_dependencies(test_tracker_service omnislam-tracker)
  gtest_discover_tests(test_tracker_service PROPERTIES LABELS multiprocess RUN_SERIAL TRUE TIMEOUT 180)
endif()
