# omnislam-trace-stats: latency / throughput of a recorded run from its Trace stamps (docs/bench-pipeline.md).
add_library(omnislam_trace_stats STATIC trace_stats.cpp)
target_include_directories(omnislam_trace_stats PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omnislam_trace_stats PUBLIC omnislam::core nlohmann_json::nlohmann_json
  PRIVATE omnislam::mcap omnislam::msg)

add_executable(omnislam-trace-stats main.cpp)
target_link_libraries(omnislam-trace-stats PRIVATE omnislam_trace_stats CLI11::CLI11)
install(TARGETS omnislam-trace-stats RUNTIME DESTINATION bin)

# omnislam-tracker-reference: our tracker vs plain OpenCV pyramid + FAST + KLT on the same images.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs video features2d)
add_executable(omnislam-tracker-reference tracker_reference.cpp)
target_include_directories(omnislam-tracker-reference PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(omnislam-tracker-reference PRIVATE omnislam::tracking omnislam::camera nlohmann_json::nlohmann_json
  CLI11::CLI11 ${OpenCV_LIBS})
install(TARGETS omnislam-tracker-reference RUNTIME DESTINATION bin)

# omnislam-bench-report: the table and combined JSON of tools/bench-pipeline.
add_executable(omnislam-bench-report bench_report.cpp)
target_link_libraries(omnislam-bench-report PRIVATE nlohmann_json::nlohmann_json CLI11::CLI11)
install(TARGETS omnislam-bench-report RUNTIME DESTINATION bin)
