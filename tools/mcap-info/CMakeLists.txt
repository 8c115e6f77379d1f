# omnislam-mcap-info: summary of an MCAP file (topics, types, counts, rates, compression).
add_executable(omnislam-mcap-info main.cpp)
target_include_directories(omnislam-mcap-info PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(omnislam-mcap-info PRIVATE omnislam::mcap CLI11::CLI11)
install(TARGETS omnislam-mcap-info RUNTIME DESTINATION bin)
