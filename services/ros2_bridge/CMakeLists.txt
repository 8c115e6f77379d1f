# omnislam-ros2-bridge: our output as ROS 2 topics over DDS (docs/ros2.md).
# Ros2Output holds the message logic (tests drive it in-process).
add_library(omnislam_ros2_output STATIC ros2_output.cpp)
add_library(omnislam::ros2_output ALIAS omnislam_ros2_output)
target_include_directories(omnislam_ros2_output PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omnislam_ros2_output PUBLIC omnislam::msg_ros2 Eigen3::Eigen)

add_executable(omnislam-ros2-bridge main.cpp)
target_link_libraries(omnislam-ros2-bridge PRIVATE omnislam::ros2_output omnislam::transport CLI11::CLI11)
