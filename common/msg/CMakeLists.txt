# omnislam::msg — the contract's C++ message classes, CDR encode/decode, and
# semantic validation of received messages.
add_library(omnislam_msg STATIC validate.cpp)
add_library(omnislam::msg ALIAS omnislam_msg)
target_include_directories(omnislam_msg PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omnislam_msg PUBLIC omnislam::msgs omnislam::core)

# Rig description <-> RigCalibration (pulls in the camera models).
add_library(omnislam_msg_rig STATIC rig_calibration.cpp)
add_library(omnislam::msg_rig ALIAS omnislam_msg_rig)
target_link_libraries(omnislam_msg_rig PUBLIC omnislam::msg omnislam::camera)
