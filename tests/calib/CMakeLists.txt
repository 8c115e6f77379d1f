# test_calib: board detection and calibration (common/calib) on rendered
# boards with known intrinsics and on the real Theta S frames against
# Kalibr's calibrations; bad inputs; the omnislam-calibrate CLI.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d)
add_executable(test_calib
  test_simulated.cpp
  test_theta_s_calibration.cpp
  test_bad_input.cpp
  test_extrinsics.cpp
)
target_include_directories(test_calib PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(test_calib PRIVATE omnislam::calib omnislam::camera omnislam::test_data
  GTest::gtest_main opencv_core opencv_imgproc opencv_imgcodecs)
gtest_discover_tests(test_calib PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# omnislam-calibrate end to end (spawns the tool: not `unit`, as tests/tools).
add_executable(test_calib_cli test_cli.cpp)
target_include_directories(test_calib_cli PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(test_calib_cli PRIVATE omnislam::calib omnislam::camera
  GTest::gtest_main opencv_core opencv_imgproc opencv_imgcodecs)
target_compile_definitions(test_calib_cli PRIVATE
  OMNISLAM_CALIBRATE_BIN="$<TARGET_FILE:omnislam-calibrate>")
add_dependencies(test_calib_cli omnislam-calibrate)
gtest_discover_tests(test_calib_cli PROPERTIES LABELS multiprocess TIMEOUT 120)

# The CLI: --help, and bad options named with a clear message.
add_test(NAME calibrate_cli.help COMMAND omnislam-calibrate --help)
set_tests_properties(calibrate_cli.help PROPERTIES LABELS unit
  PASS_REGULAR_EXPRESSION "--compare.*--reference")
add_test(NAME calibrate_cli.bad_board
  COMMAND omnislam-calibrate --images ${CMAKE_CURRENT_SOURCE_DIR} --board 8by5 --square 0.03)
set_tests_properties(calibrate_cli.bad_board PROPERTIES LABELS unit
  PASS_REGULAR_EXPRESSION "--board: expected COLSxROWS inner corners")
add_test(NAME calibrate_cli.unknown_model
  COMMAND omnislam-calibrate --images ${CMAKE_CURRENT_SOURCE_DIR} --board 8x5 --square 0.03
    --compare double-sphere,fisheye9)
set_tests_properties(calibrate_cli.unknown_model PROPERTIES LABELS unit
  PASS_REGULAR_EXPRESSION "--compare: model: unknown camera model 'fisheye9'")
add_test(NAME calibrate_cli.no_images
  COMMAND omnislam-calibrate --images ${CMAKE_CURRENT_SOURCE_DIR} --board 8x5 --square 0.03)
set_tests_properties(calibrate_cli.no_images PROPERTIES LABELS unit
  PASS_REGULAR_EXPRESSION "no .png/.jpg/.jpeg images")
