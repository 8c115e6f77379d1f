# bench_tracking: per-stage tracker cost per frame at 1616x1232 and 640x640, one core.
add_executable(bench_tracking bench_tracking.cpp)
target_include_directories(bench_tracking PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(bench_tracking PRIVATE omnislam::test_data)
target_link_libraries(bench_tracking PRIVATE omnislam::tracking omnislam::sim nlohmann_json::nlohmann_json)
