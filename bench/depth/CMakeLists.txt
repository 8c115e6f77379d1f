# bench_depth: ms per 100 k-point scan + 5 x 600 features (grid vs kd-tree).
add_executable(bench_depth bench_depth.cpp)
target_include_directories(bench_depth PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(bench_depth PRIVATE omnislam::depth)
