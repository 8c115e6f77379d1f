# Tools room: evaluation tools run as processes on hand-made inputs with known answers.
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
add_executable(test_evaluate_depth test_evaluate_depth.cpp)
target_include_directories(test_evaluate_depth PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(test_evaluate_depth PRIVATE
  OMNISLAM_EVALUATE_DEPTH="$<TARGET_FILE:omnislam-evaluate-depth>")
target_link_libraries(test_evaluate_depth PRIVATE omnislam::dataset opencv_core opencv_imgcodecs
  nlohmann_json::nlohmann_json GTest::gtest_main)
add_dependencies(test_evaluate_depth omnislam-evaluate-depth)
gtest_discover_tests(test_evaluate_depth PROPERTIES LABELS multiprocess TIMEOUT 60)

# omnislam-trace-stats on a hand-made recording with known Trace stamps (exact percentiles and stages).
add_executable(test_trace_stats test_trace_stats.cpp)
target_include_directories(test_trace_stats PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(test_trace_stats PRIVATE OMNISLAM_TRACE_STATS="$<TARGET_FILE:omnislam-trace-stats>")
target_link_libraries(test_trace_stats PRIVATE omnislam::dataset omnislam::msg nlohmann_json::nlohmann_json GTest::gtest_main)
add_dependencies(test_trace_stats omnislam-trace-stats)
gtest_discover_tests(test_trace_stats PROPERTIES LABELS multiprocess TIMEOUT 60)

# tools/bench-pipeline's options (nothing heavy runs) and omnislam-bench-report on hand-made pieces.
add_test(NAME bench_pipeline_options
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/bench_pipeline_options.sh ${PROJECT_SOURCE_DIR}/tools/bench-pipeline
          $<TARGET_FILE:omnislam-bench-report>)
set_tests_properties(bench_pipeline_options PROPERTIES LABELS unit TIMEOUT 60)
