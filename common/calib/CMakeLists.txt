# omnislam::calib — camera calibration from checkerboard images: board
# detection (OpenCV), intrinsic fit of any camera model (Ceres), reports and
# rig files. No DDS. Used by tools/calibrate (docs/calibration.md).
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d)
find_package(Ceres 2.1 REQUIRED)
add_library(omnislam_calib STATIC
  board.cpp
  calibrate.cpp
  report.cpp
  image_folder.cpp
  extrinsics.cpp
)
add_library(omnislam::calib ALIAS omnislam_calib)
target_include_directories(omnislam_calib PUBLIC ${PROJECT_SOURCE_DIR} ${OpenCV_INCLUDE_DIRS})
target_link_libraries(omnislam_calib
  PUBLIC omnislam::camera omnislam::core opencv_core
  PRIVATE omnislam::image Ceres::ceres opencv_imgproc opencv_imgcodecs opencv_calib3d fmt::fmt)
