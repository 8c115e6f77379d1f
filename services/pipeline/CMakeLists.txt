# omnislam::pipeline — every service's node chained in one process (no DDS):
# the reference that the services must reproduce in lockstep, and the fast
# evaluation path (tools/inprocess).
add_library(omnislam_pipeline STATIC inprocess.cpp)
add_library(omnislam::pipeline ALIAS omnislam_pipeline)
target_include_directories(omnislam_pipeline PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omnislam_pipeline
  PUBLIC omnislam::tracker_shell omnislam::depth_node omnislam::budget_node omnislam::optimiser_node
         omnislam::dataset omnislam::msg omnislam::msg_rig
  PRIVATE omnislam::image_wire yaml-cpp fmt::fmt)
