# omnislam-calibrate: camera intrinsics of any model from checkerboard images
# (docs/calibration.md). A thin shell over omnislam::calib (common/calib).
add_executable(omnislam-calibrate main.cpp)
target_link_libraries(omnislam-calibrate PRIVATE omnislam::calib omnislam::camera omnislam::core
  CLI11::CLI11 fmt::fmt)
install(TARGETS omnislam-calibrate RUNTIME DESTINATION bin)
