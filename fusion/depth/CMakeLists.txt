# omnislam::depth — LiDAR depth for visual features (pure C++, no DDS).
# FLANN (kd-tree index) stays inside angular_index.cpp.
find_package(flann REQUIRED)

add_library(omnislam_depth STATIC
  depth_config.cpp
  angular_index.cpp
  plane_fit.cpp
  pose_history.cpp
  depth_registrar.cpp
)
add_library(omnislam::depth ALIAS omnislam_depth)
target_include_directories(omnislam_depth PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omnislam_depth
  PUBLIC omnislam::camera omnislam::core Eigen3::Eigen
  PRIVATE flann::flann_cpp yaml-cpp fmt::fmt)
