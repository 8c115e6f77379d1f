# omnislam::msg — the contract's C++ message classes, CDR encode/decode, and
# semantic validation of received messages.
add_library(omnislam_msg STATIC validate.cpp map_state.cpp)
add_library(omnislam::msg ALIAS omnislam_msg)
target_include_directories(omnislam_msg PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omnislam_msg PUBLIC omnislam::msgs omnislam::core)

# Rig description <-> RigCalibration (pulls in the camera models).
add_library(omnislam_msg_rig STATIC rig_calibration.cpp)
add_library(omnislam::msg_rig ALIAS omnislam_msg_rig)
target_link_libraries(omnislam_msg_rig PUBLIC omnislam::msg omnislam::camera)

# The contract's IDL text, embedded for MCAP schemas (common/msg/idl_text.hpp).
set(_idl_deps "")
foreach(name IN LISTS OMNISLAM_IDL_NAMES)
  list(APPEND _idl_deps ${PROJECT_SOURCE_DIR}/idl/omnislam/${name}.idl)
endforeach()
string(REPLACE ";" "|" _idl_names "${OMNISLAM_IDL_NAMES}")
set(_idl_cpp ${CMAKE_CURRENT_BINARY_DIR}/idl_text.cpp)
add_custom_command(
  OUTPUT ${_idl_cpp}
  COMMAND ${CMAKE_COMMAND} -DOUT=${_idl_cpp} -DIDL_ROOT=${PROJECT_SOURCE_DIR}/idl
          -DNAMES=${_idl_names} -P ${PROJECT_SOURCE_DIR}/cmake/embed_idl.cmake
  DEPENDS ${_idl_deps} ${PROJECT_SOURCE_DIR}/cmake/embed_idl.cmake
  COMMENT "embedding the IDL text of the contract"
  VERBATIM)
add_library(omnislam_msg_idl STATIC ${_idl_cpp})
add_library(omnislam::msg_idl ALIAS omnislam_msg_idl)
target_include_directories(omnislam_msg_idl PUBLIC ${PROJECT_SOURCE_DIR})

# ROS 2 message types (idl/ros2/) with their DDS type names and helpers.
add_library(omnislam_msg_ros2 STATIC ros2.cpp)
add_library(omnislam::msg_ros2 ALIAS omnislam_msg_ros2)
target_link_libraries(omnislam_msg_ros2 PUBLIC omnislam::msg omnislam::ros2_msgs)
