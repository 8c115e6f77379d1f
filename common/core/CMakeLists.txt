# omnislam::core — error values, logging, time, child processes, heap settings. Header-light, used everywhere.
add_library(omnislam_core STATIC log.cpp memory.cpp subprocess.cpp)
add_library(omnislam::core ALIAS omnislam_core)
target_include_directories(omnislam_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omnislam_core PUBLIC spdlog::spdlog fmt::fmt Threads::Threads)
