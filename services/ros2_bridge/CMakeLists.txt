# omnislam-ros2-bridge: our output as ROS 2 topics over DDS (docs/ros2.md).
# Ros2Output holds the message logic (tests drive it in-process).
add_library(omnislam_ros2_output STATIC ros2_output.cpp)
add_library(omnislam::ros2_output ALIAS omnislam_ros2_output)
target_include_directories(omnislam_ros2_output PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omnislam_ros2_output PUBLIC omnislam::msg_ros2 Eigen3::Eigen)

add_executable(omnislam-ros2-bridge main.cpp)
target_link_libraries(omnislam-ros2-bridge PRIVATE omnislam::ros2_output omnislam::transport CLI11::CLI11)

# omnislam-ros2-input: live ROS 2 sensor topics in (Ros2Input holds the message logic).
add_library(omnislam_ros2_input STATIC ros2_input.cpp)
add_library(omnislam::ros2_input ALIAS omnislam_ros2_input)
target_include_directories(omnislam_ros2_input PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omnislam_ros2_input PUBLIC omnislam::dataset omnislam::msg_ros2)

add_executable(omnislam-ros2-input input_main.cpp)
target_link_libraries(omnislam-ros2-input PRIVATE omnislam::ros2_input omnislam::msg_rig omnislam::transport CLI11::CLI11)
