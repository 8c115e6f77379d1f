# libFuzzer targets (docs/robustness.md "Fuzzing"; tools/run-fuzz builds and
# runs them). Only with -DOMNISLAM_FUZZ=ON (clang): the whole tree is then
# compiled with -fsanitize=fuzzer-no-link,address,undefined (top-level
# CMakeLists.txt) and these executables are linked with -fsanitize=fuzzer.
# `cmake --build build-fuzz --target omnislam_fuzz` builds them and only the
# libraries they need.
#
# Each target calls the project's reader code itself. Readers that live in a
# library whose other parts are heavy to build under the sanitizers (the
# tracker, the estimator with Ceres, the DDS transport, the launcher's
# supervisor) are compiled here from their own source file
# (omnislam_fuzz_sources below), not copied.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)

set(OMNISLAM_FUZZ_TARGETS "")
function(omnislam_fuzz_target name)
  cmake_parse_arguments(F "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${name}.cpp ${F_SOURCES})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE omnislam::core ${F_LIBS})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  set(OMNISLAM_FUZZ_TARGETS ${OMNISLAM_FUZZ_TARGETS} ${name} PARENT_SCOPE)
endfunction()

set(src ${PROJECT_SOURCE_DIR})
omnislam_fuzz_target(fuzz_mcap_reader LIBS omnislam::mcap)
omnislam_fuzz_target(fuzz_mcap_dataset LIBS omnislam::dataset omnislam::eval_mcap)
omnislam_fuzz_target(fuzz_cdr LIBS omnislam::msg omnislam::msg_rig)
omnislam_fuzz_target(fuzz_rig_yaml LIBS omnislam::camera)
omnislam_fuzz_target(fuzz_kalibr_yaml LIBS omnislam::camera)
omnislam_fuzz_target(fuzz_camodocal_yaml LIBS omnislam::camera)
omnislam_fuzz_target(fuzz_config_yaml
  SOURCES ${src}/fusion/tracking/tracker_config.cpp ${src}/fusion/budget/budget_config.cpp
          ${src}/fusion/depth/depth_config.cpp ${src}/common/transport/config.cpp
  LIBS omnislam::camera yaml-cpp fmt::fmt Eigen3::Eigen)
target_compile_definitions(fuzz_config_yaml PRIVATE  # as omnislam_transport (common/transport)
  OMNISLAM_DEFAULT_TRANSPORT_CONFIG="${PROJECT_SOURCE_DIR}/deploy/transport-loopback-fastdds.yaml")
omnislam_fuzz_target(fuzz_qos_yaml SOURCES ${src}/common/transport/qos.cpp LIBS yaml-cpp fmt::fmt)
omnislam_fuzz_target(fuzz_launch_yaml SOURCES ${src}/tools/launch/launch_file.cpp LIBS yaml-cpp fmt::fmt)
omnislam_fuzz_target(fuzz_resume_state SOURCES ${src}/services/pose_optimiser/resume_state.cpp
  LIBS omnislam::msg Eigen3::Eigen fmt::fmt)
omnislam_fuzz_target(fuzz_trajectory LIBS omnislam::eval)
omnislam_fuzz_target(fuzz_kitti_dataset LIBS omnislam::dataset)
omnislam_fuzz_target(fuzz_euroc_dataset LIBS omnislam::dataset)
omnislam_fuzz_target(fuzz_image_decode SOURCES ${src}/services/tracker/image_decode.cpp
  LIBS omnislam::image omnislam::dataset omnislam::msg opencv_core opencv_imgproc fmt::fmt)
omnislam_fuzz_target(fuzz_image_wire LIBS omnislam::image_wire)
target_include_directories(fuzz_image_decode PRIVATE ${OpenCV_INCLUDE_DIRS})

# The seed corpus writer (tools/make-fuzz-corpus), a plain executable.
add_executable(fuzz_make_corpus make_corpus.cpp ${src}/services/pose_optimiser/resume_state.cpp)
target_include_directories(fuzz_make_corpus PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(fuzz_make_corpus PRIVATE omnislam::dataset omnislam::camera omnislam::msg_rig
  opencv_core opencv_imgcodecs fmt::fmt)

add_custom_target(omnislam_fuzz DEPENDS ${OMNISLAM_FUZZ_TARGETS})
# The list tools/run-fuzz runs (one name a line).
file(GENERATE OUTPUT ${CMAKE_BINARY_DIR}/fuzz-targets.txt CONTENT "$<JOIN:${OMNISLAM_FUZZ_TARGETS},\n>\n")
