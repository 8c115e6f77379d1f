# ROS 2 room (#26): ROS 2 message types on the DDS wire without ROS.
set(OMNISLAM_DEPLOY_DIR ${PROJECT_SOURCE_DIR}/deploy)

# Byte layouts derived by hand from the .msg definitions; names, stamps.
add_executable(test_ros2_cdr test_ros2_cdr.cpp)
target_include_directories(test_ros2_cdr PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(test_ros2_cdr PRIVATE omnislam::msg_ros2 GTest::gtest_main)
gtest_discover_tests(test_ros2_cdr PROPERTIES LABELS unit)

# Independent reference: Foxglove's ROS 2 serializer (node, npm packages
# installed into the build tree by the ros2_npm_ci fixture; network, so not `unit`).
find_program(NODE_EXECUTABLE NAMES node nodejs)
find_program(NPM_EXECUTABLE npm)
set(ROS2_REFERENCE_DIR ${CMAKE_CURRENT_BINARY_DIR}/cdr_reference)
foreach(f package.json package-lock.json encode.js)
  configure_file(cdr_reference/${f} ${ROS2_REFERENCE_DIR}/${f} COPYONLY)
endforeach()
add_test(NAME ros2_npm_ci
  COMMAND ${CMAKE_COMMAND} -DNPM=${NPM_EXECUTABLE} -DDIR=${ROS2_REFERENCE_DIR}
          "-DWHAT=the ROS 2 CDR reference (tests/ros2/cdr_reference)"
          -P ${PROJECT_SOURCE_DIR}/tests/support/npm_ci.cmake)
set_tests_properties(ros2_npm_ci PROPERTIES FIXTURES_SETUP ros2_npm LABELS multiprocess TIMEOUT 300)
add_executable(test_ros2_npm test_ros2_npm.cpp)
target_include_directories(test_ros2_npm PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(test_ros2_npm PRIVATE
  OMNISLAM_NODE="${NODE_EXECUTABLE}" OMNISLAM_ROS2_CDR_REFERENCE="${ROS2_REFERENCE_DIR}/encode.js")
target_link_libraries(test_ros2_npm PRIVATE omnislam::msg_ros2 nlohmann_json::nlohmann_json GTest::gtest_main)
gtest_discover_tests(test_ros2_npm PROPERTIES LABELS multiprocess FIXTURES_REQUIRED ros2_npm TIMEOUT 120)

# Cross-vendor DDS round trips of the ROS 2 types (domain 200 or OMNISLAM_DOMAIN_ID).
add_executable(test_ros2_dds test_ros2_dds.cpp)
target_include_directories(test_ros2_dds PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(test_ros2_dds PRIVATE OMNISLAM_DEPLOY_DIR="${OMNISLAM_DEPLOY_DIR}")
target_link_libraries(test_ros2_dds PRIVATE omnislam::msg_ros2 omnislam::transport GTest::gtest_main)
gtest_discover_tests(test_ros2_dds PROPERTIES LABELS dds RUN_SERIAL TRUE TIMEOUT 120)

# ROS 2 bags: T_rig_cam / T_rig_lidar from /tf_static (bags built in the test).
add_executable(test_ros2_tf test_ros2_tf.cpp)
target_include_directories(test_ros2_tf PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(test_ros2_tf PRIVATE omnislam::dataset GTest::gtest_main)
gtest_discover_tests(test_ros2_tf PROPERTIES LABELS unit)

# omnislam-ros2-bridge's message logic, in-process.
add_executable(test_ros2_output test_ros2_output.cpp)
target_include_directories(test_ros2_output PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(test_ros2_output PRIVATE omnislam::ros2_output GTest::gtest_main)
gtest_discover_tests(test_ros2_output PROPERTIES LABELS unit)

# omnislam-ros2-bridge as a process (Fast DDS), Cyclone subscribers of the
# ROS 2 types (domain 201 or OMNISLAM_DOMAIN_ID + 1).
# A plain C subscriber (Cyclone's C API, idlc types of idl/ros2/) of the bridge's output.
add_executable(ros2_echo_c c_client/ros2_echo.c)
target_link_libraries(ros2_echo_c PRIVATE omnislam::ros2_msgs_c)
add_executable(test_ros2_bridge test_ros2_bridge.cpp)
target_include_directories(test_ros2_bridge PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(test_ros2_bridge PRIVATE OMNISLAM_DEPLOY_DIR="${OMNISLAM_DEPLOY_DIR}"
  OMNISLAM_ROS2_BRIDGE="$<TARGET_FILE:omnislam-ros2-bridge>" OMNISLAM_ROS2_ECHO_C="$<TARGET_FILE:ros2_echo_c>")
target_link_libraries(test_ros2_bridge PRIVATE omnislam::ros2_output omnislam::transport GTest::gtest_main)
add_dependencies(test_ros2_bridge omnislam-ros2-bridge ros2_echo_c)
gtest_discover_tests(test_ros2_bridge PROPERTIES LABELS multiprocess RUN_SERIAL TRUE TIMEOUT 180)

# ROS 2 sensor messages -> our events / messages (the input adapter's logic).
add_executable(test_ros2_convert test_ros2_convert.cpp)
target_include_directories(test_ros2_convert PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(test_ros2_convert PRIVATE omnislam::ros2_input GTest::gtest_main)
gtest_discover_tests(test_ros2_convert PROPERTIES LABELS unit)

# omnislam-ros2-input as a process (Cyclone) fed by a stand-in ROS 2 driver
# (Fast DDS; domain 202 or OMNISLAM_DOMAIN_ID + 2).
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
add_executable(test_ros2_input test_ros2_input.cpp)
target_include_directories(test_ros2_input PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(test_ros2_input PRIVATE OMNISLAM_DEPLOY_DIR="${OMNISLAM_DEPLOY_DIR}"
  OMNISLAM_ROS2_INPUT="$<TARGET_FILE:omnislam-ros2-input>")
target_link_libraries(test_ros2_input PRIVATE omnislam::ros2_input omnislam::msg_rig omnislam::transport
                      ${OpenCV_LIBS} GTest::gtest_main)
add_dependencies(test_ros2_input omnislam-ros2-input)
gtest_discover_tests(test_ros2_input PROPERTIES LABELS multiprocess RUN_SERIAL TRUE TIMEOUT 180)

# deploy/launch/ros2-live.yaml expands as documented (omnislam-launch --dry-run).
add_executable(test_ros2_launch test_ros2_launch.cpp)
target_include_directories(test_ros2_launch PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(test_ros2_launch PRIVATE OMNISLAM_DEPLOY_DIR="${OMNISLAM_DEPLOY_DIR}"
  OMNISLAM_LAUNCH_EXE="$<TARGET_FILE:omnislam-launch>")
target_link_libraries(test_ros2_launch PRIVATE omnislam::camera GTest::gtest_main)
add_dependencies(test_ros2_launch omnislam-launch)
gtest_discover_tests(test_ros2_launch PROPERTIES LABELS multiprocess TIMEOUT 60)

# The issue's round trip: a stand-in ROS 2 driver -> omnislam-ros2-input -> the
# pipeline services == the in-process run, bit for bit (domain 203 or OMNISLAM_DOMAIN_ID + 3).
add_executable(test_ros2_roundtrip test_ros2_roundtrip.cpp)
target_include_directories(test_ros2_roundtrip PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(test_ros2_roundtrip PRIVATE OMNISLAM_DEPLOY_DIR="${OMNISLAM_DEPLOY_DIR}"
  OMNISLAM_SIMULATE="$<TARGET_FILE:omnislam-simulate>" OMNISLAM_BIN="${CMAKE_BINARY_DIR}/bin")
target_link_libraries(test_ros2_roundtrip PRIVATE omnislam::pipeline omnislam::image_wire omnislam::msg_ros2
                      omnislam::transport omnislam::mcap GTest::gtest_main)
add_dependencies(test_ros2_roundtrip omnislam-simulate omnislam-bin-links omnislam-ros2-input omnislam-tracker
  omnislam-depth-registration omnislam-budget-manager omnislam-pose-optimiser)
gtest_discover_tests(test_ros2_roundtrip PROPERTIES LABELS multiprocess RUN_SERIAL TRUE TIMEOUT 600)
