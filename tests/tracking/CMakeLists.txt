# test_tracking: bearing RANSAC (closed forms, injected outliers), config,
# quota selection, the tracker on real images (Theta S, nuScenes) and on
# exact synthetic rotations, bad images.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)

add_executable(test_tracking
  test_bearing_ransac.cpp
  test_config_select.cpp
  test_tracker.cpp)
target_include_directories(test_tracking PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(test_tracking PRIVATE OMNISLAM_SHARED_DATA_DIR="${OMNISLAM_SHARED_DATA_DIR}")
target_link_libraries(test_tracking PRIVATE omnislam::tracking nlohmann_json::nlohmann_json
                      GTest::gtest_main ${OpenCV_LIBS})
gtest_discover_tests(test_tracking PROPERTIES LABELS unit)
