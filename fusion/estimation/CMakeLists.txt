# omnislam::estimation — the panoramic pose optimiser core: sphere
# reprojection functors (Ceres, internal), pose-only optimisation, P3P +
# RANSAC on bearings, triangulation, the in-process odometry front-end.
# Public headers need only Eigen; Ceres stays in the .cpp files and in the
# internal sphere_cost.hpp (used by the tests).
find_package(Ceres 2.1 REQUIRED)
add_library(omnislam_estimation STATIC
  bearing_observation.cpp
  pose_optimizer.cpp
  p3p.cpp
  ransac_pose.cpp
  triangulation.cpp
  local_ba.cpp
  motion_model.cpp
  extrinsics_refinement.cpp
  # PanoramicOdometry: process() in panoramic_odometry.cpp, one file per step.
  panoramic_odometry.cpp
  odometry_options.cpp
  odometry_initialiser.cpp
  odometry_association.cpp
  odometry_solve.cpp
  pose_guard.cpp
  odometry_recovery.cpp
  odometry_local_map.cpp
  odometry_keyframes.cpp
)
add_library(omnislam::estimation ALIAS omnislam_estimation)
target_include_directories(omnislam_estimation PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omnislam_estimation
  PUBLIC Eigen3::Eigen omnislam::core omnislam::camera
  PRIVATE Ceres::ceres omnislam::eval)
# The optimiser: section of a YAML config (odometry_config.hpp).
target_sources(omnislam_estimation PRIVATE odometry_config.cpp)
target_link_libraries(omnislam_estimation PRIVATE yaml-cpp fmt::fmt)
target_link_libraries(omnislam_estimation PUBLIC Threads::Threads)
target_link_libraries(omnislam_estimation PUBLIC omnislam::geometry)
