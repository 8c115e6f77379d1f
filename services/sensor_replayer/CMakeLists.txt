# omnislam-sensor-replayer: a thin shell around replay::Replayer (testable in-process).
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
add_library(omnislam_replayer STATIC replayer.cpp image_wire.cpp)
add_library(omnislam::replayer ALIAS omnislam_replayer)
target_include_directories(omnislam_replayer PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omnislam_replayer PUBLIC omnislam::dataset omnislam::transport PRIVATE ${OpenCV_LIBS})

add_executable(omnislam-sensor-replayer main.cpp)
target_link_libraries(omnislam-sensor-replayer PRIVATE omnislam::replayer CLI11::CLI11)
install(TARGETS omnislam-sensor-replayer RUNTIME DESTINATION bin)
