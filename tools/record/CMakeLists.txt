# omnislam-record: omnislam topics -> MCAP (thin shell around record::Recorder).
add_library(omnislam_recorder STATIC recorder.cpp)
target_include_directories(omnislam_recorder PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omnislam_recorder PUBLIC omnislam::dataset omnislam::transport)
add_executable(omnislam-record main.cpp)
target_link_libraries(omnislam-record PRIVATE omnislam_recorder CLI11::CLI11)
install(TARGETS omnislam-record RUNTIME DESTINATION bin)
