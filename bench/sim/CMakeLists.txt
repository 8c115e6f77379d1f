# bench_sim: render / LiDAR / PNG times per simulator preset (prints a table).
add_executable(bench_sim bench_sim.cpp)
target_link_libraries(bench_sim PRIVATE omnislam::sim fmt::fmt)
