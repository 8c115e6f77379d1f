# omnislam::dataset — recorded sensor data as one time-ordered event stream:
# EuRoC/ASL folders, KITTI raw drives, MCAP (ours and ROS 2 bags); the EuRoC
# folder writer and the contract MCAP writer. No OpenCV (images stay encoded).
add_library(omnislam_dataset STATIC
  dataset.cpp
  files.cpp
  item_reader.cpp
  euroc.cpp
  kitti.cpp
  mcap_dataset.cpp
  tf_tree.cpp
  ros2_convert.cpp
  contract_mcap.cpp
  convert.cpp
  prefetch.cpp
  dropout.cpp)
add_library(omnislam::dataset ALIAS omnislam_dataset)
target_include_directories(omnislam_dataset PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omnislam_dataset
  PUBLIC omnislam::camera omnislam::mcap omnislam::msg omnislam::msg_rig omnislam::msg_idl omnislam::msg_ros2
  PRIVATE yaml-cpp Threads::Threads)
