# omnislam::sim — the rig simulator: procedural world, trajectories, ray-cast
# rendering through any camera model, spinning LiDAR, presets, sequences,
# and the EuRoC/Kalibr dataset writer. No OpenCV in its headers (images are
# plain structs); OpenCV is used only to write PNGs in dataset_writer.cpp.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
add_library(omnislam_sim STATIC
  world.cpp
  trajectory.cpp
  render.cpp
  lidar.cpp
  presets.cpp
  sequence.cpp
  sensor_effects.cpp
  dataset_writer.cpp
)
add_library(omnislam::sim ALIAS omnislam_sim)
target_include_directories(omnislam_sim PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omnislam_sim
  PUBLIC omnislam::camera omnislam::core Eigen3::Eigen Threads::Threads
  PRIVATE fmt::fmt opencv_core opencv_imgproc opencv_imgcodecs)
# The per-pixel hot loop (ray cast + procedural texture) profits from -O3;
# no errno from sqrt/log lets them inline.
target_compile_options(omnislam_sim PRIVATE -O3 -fno-math-errno)
