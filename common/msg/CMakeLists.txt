# omnislam::msg — the contract's C++ message classes + CDR encode/decode.
add_library(omnislam_msg INTERFACE)
add_library(omnislam::msg ALIAS omnislam_msg)
target_include_directories(omnislam_msg INTERFACE ${PROJECT_SOURCE_DIR})
target_link_libraries(omnislam_msg INTERFACE omnislam::msgs omnislam::core)
