# omnislam::camera — camera models (header-only templates on Eigen), the
# run-time CameraModel/Camera, unprojection look-up tables and rig YAML I/O.
# No OpenCV here; yaml-cpp stays inside rig_io.cpp.
add_library(omnislam_camera STATIC
  camera_model.cpp
  camera.cpp
  unprojection_table.cpp
  rig_io.cpp
)
add_library(omnislam::camera ALIAS omnislam_camera)
target_include_directories(omnislam_camera PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omnislam_camera
  PUBLIC Eigen3::Eigen omnislam::core
  PRIVATE yaml-cpp fmt::fmt)
