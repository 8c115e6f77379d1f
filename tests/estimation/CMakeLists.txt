# test_estimation: sphere functors (Jacobians vs numeric), pose-only solver,
# P3P + RANSAC, triangulation and the odometry front-end on synthetic rigs.
find_package(Ceres 2.1 REQUIRED)
add_executable(test_estimation
  test_sphere_cost.cpp
  test_pose_optimizer.cpp
  test_p3p_ransac.cpp
  test_triangulation.cpp
  test_odometry.cpp
  test_local_ba.cpp
  test_pose_guard.cpp
  test_motion_model.cpp
)
target_include_directories(test_estimation PRIVATE ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(test_estimation PRIVATE omnislam::estimation omnislam::camera omnislam::eval
  Ceres::ceres GTest::gtest_main)
gtest_discover_tests(test_estimation PROPERTIES LABELS unit)
# odometry_config: YAML keys, errors, every key documented in docs/estimation.md.
target_sources(test_estimation PRIVATE test_odometry_config.cpp)
target_sources(test_estimation PRIVATE test_extrinsics_refinement.cpp)
target_compile_definitions(test_estimation PRIVATE OMNISLAM_DOCS_DIR="${PROJECT_SOURCE_DIR}/docs")
target_link_libraries(test_estimation PRIVATE yaml-cpp)
# common/geometry: relative pose from bearings (essential decomposition, cheirality).
target_sources(test_estimation PRIVATE test_relative_pose.cpp)
target_link_libraries(test_estimation PRIVATE omnislam::geometry)
# test_estimation_sim: the fusion chain on the simulator (sim -> tracker ->
# depth -> odometry), a few seconds (unit); test_estimation_long: the whole
# 300 m loop (label long).
find_package(OpenCV REQUIRED COMPONENTS core imgproc)
add_executable(test_estimation_sim test_sim_pipeline.cpp)
target_include_directories(test_estimation_sim PRIVATE ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(test_estimation_sim PRIVATE omnislam::estimation omnislam::tracking omnislam::depth omnislam::sim
  omnislam::eval GTest::gtest_main ${OpenCV_LIBS})
gtest_discover_tests(test_estimation_sim PROPERTIES LABELS unit TIMEOUT 600)
add_executable(test_estimation_long test_sim_pipeline.cpp)
target_include_directories(test_estimation_long PRIVATE ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(test_estimation_long PRIVATE OMNISLAM_LONG=1)
target_link_libraries(test_estimation_long PRIVATE omnislam::estimation omnislam::tracking omnislam::depth omnislam::sim
  omnislam::eval GTest::gtest_main ${OpenCV_LIBS})
gtest_discover_tests(test_estimation_long TEST_PREFIX long. PROPERTIES LABELS long TIMEOUT 3600)
