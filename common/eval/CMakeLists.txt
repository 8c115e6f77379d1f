# omnislam::eval — trajectory evaluation (readers, association, alignment,
# ATE/RPE metrics, reports, gnuplot plots). Used by tools/evaluate.
add_library(omnislam_eval STATIC
  trajectory_io.cpp
  associate.cpp
  align.cpp
  start_alignment.cpp
  metrics.cpp
  evaluate.cpp
  report.cpp
  plot.cpp)
add_library(omnislam::eval ALIAS omnislam_eval)
target_include_directories(omnislam_eval PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omnislam_eval
  PUBLIC omnislam::core Eigen3::Eigen nlohmann_json::nlohmann_json)

# omnislam::eval_mcap — trajectories from our MCAP recordings (RigPose); needs
# the message classes, so only with DDS (the targets are defined later).
if(OMNISLAM_WITH_DDS)
  add_library(omnislam_eval_mcap STATIC mcap_poses.cpp)
  add_library(omnislam::eval_mcap ALIAS omnislam_eval_mcap)
  target_include_directories(omnislam_eval_mcap PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(omnislam_eval_mcap PUBLIC omnislam::eval PRIVATE omnislam::mcap omnislam::msg omnislam::msg_rig)
endif()
