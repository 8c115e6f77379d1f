# omnislam-inprocess: the whole pipeline in one process (services/pipeline), no DDS.
add_executable(omnislam-inprocess main.cpp)
target_include_directories(omnislam-inprocess PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(omnislam-inprocess PRIVATE omnislam::pipeline omnislam::eval omnislam::msg_rig CLI11::CLI11 fmt::fmt)
install(TARGETS omnislam-inprocess RUNTIME DESTINATION bin)
