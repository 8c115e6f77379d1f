# Dataset room: EuRoC / KITTI / MCAP (ours, ROS 2) readers, conversions.
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
add_executable(test_dataset test_dataset.cpp test_ros2_bag.cpp)
target_include_directories(test_dataset PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(test_dataset PRIVATE omnislam::dataset GTest::gtest_main ${OpenCV_LIBS})
gtest_discover_tests(test_dataset PROPERTIES LABELS unit)
