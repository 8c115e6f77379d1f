# omnislam-sensor-replayer: a thin shell around replay::Replayer (testable in-process).
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
# The images' wire encoding, without DDS (also used by the in-process pipeline).
add_library(omnislam_image_wire STATIC image_wire.cpp)
add_library(omnislam::image_wire ALIAS omnislam_image_wire)
target_include_directories(omnislam_image_wire PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omnislam_image_wire PUBLIC omnislam::dataset PRIVATE ${OpenCV_LIBS})
add_library(omnislam_replayer STATIC replayer.cpp)
add_library(omnislam::replayer ALIAS omnislam_replayer)
target_include_directories(omnislam_replayer PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omnislam_replayer PUBLIC omnislam::dataset omnislam::transport PRIVATE omnislam::image_wire)

add_executable(omnislam-sensor-replayer main.cpp)
target_link_libraries(omnislam-sensor-replayer PRIVATE omnislam::replayer CLI11::CLI11)
install(TARGETS omnislam-sensor-replayer RUNTIME DESTINATION bin)
