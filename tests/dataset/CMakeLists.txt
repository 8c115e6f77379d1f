# Dataset room: EuRoC / KITTI / MCAP (ours, ROS 2) readers, conversions.
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
add_executable(test_dataset test_dataset.cpp test_ros2_bag.cpp test_calibration_files.cpp)
target_include_directories(test_dataset PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(test_dataset PRIVATE omnislam::dataset GTest::gtest_main ${OpenCV_LIBS})
gtest_discover_tests(test_dataset PROPERTIES LABELS unit)

# The tools as processes (no DDS): omnislam-convert, omnislam-mcap-info.
add_executable(test_dataset_tools test_dataset_tools.cpp)
target_include_directories(test_dataset_tools PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(test_dataset_tools PRIVATE
  OMNISLAM_CONVERT="$<TARGET_FILE:omnislam-convert>"
  OMNISLAM_MCAP_INFO="$<TARGET_FILE:omnislam-mcap-info>")
target_link_libraries(test_dataset_tools PRIVATE omnislam::camera GTest::gtest_main ${OpenCV_LIBS})
add_dependencies(test_dataset_tools omnislam-convert omnislam-mcap-info)
gtest_discover_tests(test_dataset_tools PROPERTIES LABELS unit)

# The read-ahead (dataset::PrefetchReader) with the replayer's image decode.
if(TARGET omnislam::image_wire)
  find_package(OpenCV REQUIRED COMPONENTS core imgcodecs imgproc)
  add_executable(test_prefetch test_prefetch.cpp)
  target_include_directories(test_prefetch PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(test_prefetch PRIVATE omnislam::dataset omnislam::image_wire GTest::gtest_main ${OpenCV_LIBS})
  gtest_discover_tests(test_prefetch PROPERTIES LABELS unit)
endif()
