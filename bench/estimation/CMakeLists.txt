# bench_estimation: pose-only optimisation, RANSAC + P3P (Google Benchmark).
if(TARGET benchmark::benchmark)
  add_executable(bench_estimation bench_estimation.cpp)
  target_include_directories(bench_estimation PRIVATE ${PROJECT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/tests/estimation)
  target_link_libraries(bench_estimation PRIVATE omnislam::estimation omnislam::camera benchmark::benchmark)
endif()
