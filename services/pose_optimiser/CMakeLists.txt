# omnislam-pose-optimiser: the DDS shell around fusion/estimation's
# PanoramicOdometry (OptimiserNode holds the message logic so that tests run
# it in-process too). docs/pose-optimiser.md.
add_library(omnislam_optimiser_node STATIC optimiser_node.cpp resume_state.cpp)
add_library(omnislam::optimiser_node ALIAS omnislam_optimiser_node)
target_include_directories(omnislam_optimiser_node PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omnislam_optimiser_node PUBLIC omnislam::estimation omnislam::msg omnislam::msg_rig PRIVATE fmt::fmt)

add_executable(omnislam-pose-optimiser main.cpp)
target_link_libraries(omnislam-pose-optimiser PRIVATE omnislam::optimiser_node omnislam::transport CLI11::CLI11 fmt::fmt)
