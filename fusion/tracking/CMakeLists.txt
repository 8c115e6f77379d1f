# omnislam::tracking — the per-camera feature tracker (FAST + pyramidal KLT +
# ORB, bearing RANSAC, quota selection). No DDS. OpenCV appears only in
# tracker.hpp (cv::Mat images); features.hpp, select.hpp, bearing_ransac.hpp
# and tracker_config.hpp are OpenCV-free.
# The mask file is read with omnislam::image, not imgcodecs (its ~140 shared
# libraries: common/image/CMakeLists.txt).
find_package(OpenCV REQUIRED COMPONENTS core imgproc video features2d)

add_library(omnislam_tracking STATIC
  anchor.cpp
  tracker_config.cpp
  select.cpp
  tracker.cpp)
add_library(omnislam::tracking ALIAS omnislam_tracking)
target_include_directories(omnislam_tracking PUBLIC ${PROJECT_SOURCE_DIR} ${OpenCV_INCLUDE_DIRS})
target_link_libraries(omnislam_tracking
  PUBLIC omnislam::camera omnislam::core Eigen3::Eigen ${OpenCV_LIBS}
  PRIVATE omnislam::image yaml-cpp fmt::fmt)
target_link_libraries(omnislam_tracking PUBLIC omnislam::geometry)
