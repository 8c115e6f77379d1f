# bench_camera: camera model throughput (points/s), exact vs table.
if(TARGET benchmark::benchmark)
  add_executable(bench_camera bench_camera.cpp)
  target_include_directories(bench_camera PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(bench_camera PRIVATE omnislam::camera benchmark::benchmark)
endif()
