# The DDS contract. C++ classes are generated at build time with fastddsgen -cs
# (never -typeobject: Cyclone then receives nothing from Fast DDS) and C types
# with Cyclone's idlc -l c (for headless third-party clients). Nothing
# generated is committed.

find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
find_package(CycloneDDS REQUIRED)
find_program(FASTDDSGEN_EXECUTABLE fastddsgen REQUIRED)
find_program(IDLC_EXECUTABLE idlc REQUIRED)

# IDL files, in include order (common.idl is included by the others).
set(OMNISLAM_IDL_NAMES common sensors features state health replay)
# Visible to common/msg, which embeds the IDL text for MCAP schemas.
set(OMNISLAM_IDL_NAMES ${OMNISLAM_IDL_NAMES} PARENT_SCOPE)
set(IDL_ROOT ${CMAKE_CURRENT_SOURCE_DIR})
set(GEN_CPP ${CMAKE_CURRENT_BINARY_DIR}/gen/cpp/omnislam/msg)
set(GEN_C ${CMAKE_CURRENT_BINARY_DIR}/gen/c)

set(idl_files "")
set(cpp_outputs "")
set(c_outputs "")
foreach(name IN LISTS OMNISLAM_IDL_NAMES)
  list(APPEND idl_files ${IDL_ROOT}/omnislam/${name}.idl)
  list(APPEND cpp_outputs ${GEN_CPP}/${name}.h ${GEN_CPP}/${name}.cxx)
  list(APPEND c_outputs ${GEN_C}/omnislam/${name}.h ${GEN_C}/omnislam/${name}.c)
endforeach()

# One fastddsgen call for all files: it is a JVM, start-up dominates.
# The PubSubTypes it also writes are not compiled (the transport moves raw CDR).
add_custom_command(
  OUTPUT ${cpp_outputs}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${GEN_CPP}
  COMMAND ${FASTDDSGEN_EXECUTABLE} -cs -replace -d ${GEN_CPP} -I ${IDL_ROOT} ${idl_files}
          > ${CMAKE_CURRENT_BINARY_DIR}/fastddsgen.log 2>&1
  DEPENDS ${idl_files}
  COMMENT "fastddsgen: C++ types from idl/"
  VERBATIM)

# idlc needs the IDL in a sub-directory of its base dir (-b); ours are in omnislam/.
set(idlc_cmds "")
foreach(name IN LISTS OMNISLAM_IDL_NAMES)
  list(APPEND idlc_cmds COMMAND ${IDLC_EXECUTABLE} -l c -I ${IDL_ROOT} -b ${IDL_ROOT} -o ${GEN_C}
       ${IDL_ROOT}/omnislam/${name}.idl)
endforeach()
add_custom_command(
  OUTPUT ${c_outputs}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${GEN_C}
  ${idlc_cmds}
  DEPENDS ${idl_files}
  COMMENT "idlc: C types from idl/"
  VERBATIM)

# C++ message classes (Fast CDR serialisation only; no DDS headers beyond
# Fast DDS's header-only fixed_size_string).
add_library(omnislam_msgs STATIC ${cpp_outputs})
add_library(omnislam::msgs ALIAS omnislam_msgs)
# Quoted includes inside the generated files resolve next to them; users
# include "omnislam/msg/<file>.h". (The flat folder must not be on the path:
# features.h would shadow glibc's <features.h>.)
target_include_directories(omnislam_msgs PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/gen/cpp)
target_link_libraries(omnislam_msgs PUBLIC fastcdr)
target_compile_options(omnislam_msgs PRIVATE -w)

# C types for Cyclone C clients.
add_library(omnislam_msgs_c STATIC ${c_outputs})
add_library(omnislam::msgs_c ALIAS omnislam_msgs_c)
target_include_directories(omnislam_msgs_c PUBLIC ${GEN_C})
target_link_libraries(omnislam_msgs_c PUBLIC CycloneDDS::ddsc)
target_compile_options(omnislam_msgs_c PRIVATE -w)

# ROS 2 message types on the DDS wire (idl/ros2/, docs/ros2.md): generated the
# same way into their own libraries; users include "ros2/<package>.h" through
# common/msg/ros2.hpp.
set(OMNISLAM_ROS2_IDL_NAMES builtin_interfaces std_msgs geometry_msgs sensor_msgs nav_msgs tf2_msgs)
set(GEN_ROS2_CPP ${CMAKE_CURRENT_BINARY_DIR}/gen/cpp/ros2)
set(ros2_idl_files "")
set(ros2_cpp_outputs "")
set(ros2_c_outputs "")
set(ros2_idlc_cmds "")
foreach(name IN LISTS OMNISLAM_ROS2_IDL_NAMES)
  list(APPEND ros2_idl_files ${IDL_ROOT}/ros2/${name}.idl)
  list(APPEND ros2_cpp_outputs ${GEN_ROS2_CPP}/${name}.h ${GEN_ROS2_CPP}/${name}.cxx)
  list(APPEND ros2_c_outputs ${GEN_C}/ros2/${name}.h ${GEN_C}/ros2/${name}.c)
  list(APPEND ros2_idlc_cmds COMMAND ${IDLC_EXECUTABLE} -l c -I ${IDL_ROOT} -b ${IDL_ROOT} -o ${GEN_C}
       ${IDL_ROOT}/ros2/${name}.idl)
endforeach()
add_custom_command(
  OUTPUT ${ros2_cpp_outputs}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${GEN_ROS2_CPP}
  COMMAND ${FASTDDSGEN_EXECUTABLE} -cs -replace -d ${GEN_ROS2_CPP} -I ${IDL_ROOT} ${ros2_idl_files}
          > ${CMAKE_CURRENT_BINARY_DIR}/fastddsgen-ros2.log 2>&1
  DEPENDS ${ros2_idl_files}
  COMMENT "fastddsgen: C++ types from idl/ros2/"
  VERBATIM)
add_custom_command(
  OUTPUT ${ros2_c_outputs}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${GEN_C}
  ${ros2_idlc_cmds}
  DEPENDS ${ros2_idl_files}
  COMMENT "idlc: C types from idl/ros2/"
  VERBATIM)
add_library(omnislam_ros2_msgs STATIC ${ros2_cpp_outputs})
add_library(omnislam::ros2_msgs ALIAS omnislam_ros2_msgs)
target_include_directories(omnislam_ros2_msgs PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/gen/cpp)
target_link_libraries(omnislam_ros2_msgs PUBLIC fastcdr)
target_compile_options(omnislam_ros2_msgs PRIVATE -w)
add_library(omnislam_ros2_msgs_c STATIC ${ros2_c_outputs})
add_library(omnislam::ros2_msgs_c ALIAS omnislam_ros2_msgs_c)
target_include_directories(omnislam_ros2_msgs_c PUBLIC ${GEN_C})
target_link_libraries(omnislam_ros2_msgs_c PUBLIC CycloneDDS::ddsc)
target_compile_options(omnislam_ros2_msgs_c PRIVATE -w)
