# omnislam-depth-registration: the DDS shell around fusion/depth (DepthNode
# holds the message logic so that tests run it in-process too).
add_library(omnislam_depth_node STATIC depth_node.cpp)
add_library(omnislam::depth_node ALIAS omnislam_depth_node)
target_include_directories(omnislam_depth_node PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omnislam_depth_node PUBLIC omnislam::depth omnislam::msg omnislam::msg_rig PRIVATE fmt::fmt)

add_executable(omnislam-depth-registration main.cpp)
target_link_libraries(omnislam-depth-registration PRIVATE omnislam::depth_node omnislam::transport CLI11::CLI11)
