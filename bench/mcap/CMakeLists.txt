# bench_mcap: MCAP write/read throughput per compression on image-sized messages.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
add_executable(bench_mcap bench_mcap.cpp)
target_include_directories(bench_mcap PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(bench_mcap PRIVATE omnislam::test_data)
target_link_libraries(bench_mcap PRIVATE omnislam::mcap ${OpenCV_LIBS})
