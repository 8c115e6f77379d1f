# bench_estimation: pose-only optimisation, RANSAC + P3P (Google Benchmark).
if(TARGET benchmark::benchmark)
  add_executable(bench_estimation bench_estimation.cpp)
  target_include_directories(bench_estimation PRIVATE ${PROJECT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/tests/estimation)
  target_link_libraries(bench_estimation PRIVATE omnislam::estimation omnislam::camera benchmark::benchmark)
endif()
# bench_sim_oracle: the simulator pipeline with the tracker's bearings / the
# LiDAR's ranges replaced by the truth (where the drift comes from).
find_package(OpenCV REQUIRED COMPONENTS core imgproc)
add_executable(bench_sim_oracle bench_sim_oracle.cpp)
target_include_directories(bench_sim_oracle PRIVATE ${PROJECT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/tests/estimation)
target_link_libraries(bench_sim_oracle PRIVATE omnislam::estimation omnislam::tracking omnislam::depth omnislam::sim
  omnislam::eval ${OpenCV_LIBS})
