# test_camera: camera models, tables, rig I/O, OpenCV references, Theta S data.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d ccalib)
find_package(Ceres QUIET)

add_executable(test_camera
  test_models.cpp
  test_closed_forms.cpp
  test_opencv.cpp
  test_unprojection_table.cpp
  test_rig_io.cpp
  test_theta_s.cpp
)
target_include_directories(test_camera PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(test_camera PRIVATE omnislam::camera GTest::gtest_main ${OpenCV_LIBS})
target_link_libraries(test_camera PRIVATE omnislam::test_data)
if(Ceres_FOUND)
  target_sources(test_camera PRIVATE test_jet.cpp)
  target_link_libraries(test_camera PRIVATE Ceres::ceres)
endif()
gtest_discover_tests(test_camera PROPERTIES LABELS unit)
