# test_sim: the rig simulator against independent references (brute-force
# ray casting, signed distances, camera projection, trajectory closed forms,
# OpenCV FAST/KLT, the common/eval readers).
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs video features2d)
add_executable(test_sim
  test_geometry.cpp
  test_lidar.cpp
  test_trajectory.cpp
  test_sequence.cpp
  test_trackable.cpp
  test_dataset.cpp
  test_sensor_effects.cpp
)
target_include_directories(test_sim PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(test_sim PRIVATE omnislam::sim omnislam::eval GTest::gtest_main fmt::fmt yaml-cpp ${OpenCV_LIBS})
gtest_discover_tests(test_sim PROPERTIES LABELS unit)

# The command-line tool end to end (tiny run + bad options named in errors).
add_test(NAME sim_cli
  COMMAND ${CMAKE_COMMAND}
    -DSIMULATE=$<TARGET_FILE:omnislam-simulate>
    -DWORK=${CMAKE_CURRENT_BINARY_DIR}/cli
    -P ${CMAKE_CURRENT_SOURCE_DIR}/check_cli.cmake)
set_tests_properties(sim_cli PROPERTIES LABELS unit)
