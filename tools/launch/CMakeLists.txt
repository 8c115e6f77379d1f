# omnislam-launch: the launcher / supervisor (docs/launch.md).
add_library(omnislam_launch STATIC launch_file.cpp supervisor.cpp health_watch.cpp progress_watch.cpp usage_report.cpp)
target_include_directories(omnislam_launch PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omnislam_launch PUBLIC omnislam::transport omnislam::core omnislam::eval omnislam::msg_rig yaml-cpp
  PRIVATE omnislam::mcap fmt::fmt)

add_executable(omnislam-launch main.cpp)
target_compile_definitions(omnislam-launch PRIVATE OMNISLAM_BIN_DIR="${OMNISLAM_BIN_DIR}")
target_link_libraries(omnislam-launch PRIVATE omnislam_launch omnislam::camera omnislam::dataset CLI11::CLI11)
install(TARGETS omnislam-launch RUNTIME DESTINATION bin)
