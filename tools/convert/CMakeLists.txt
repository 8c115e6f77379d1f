# omnislam-convert: EuRoC/KITTI folder <-> MCAP.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
add_executable(omnislam-convert main.cpp)
target_include_directories(omnislam-convert PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(omnislam-convert PRIVATE omnislam::dataset omnislam::image_wire CLI11::CLI11 ${OpenCV_LIBS})
install(TARGETS omnislam-convert RUNTIME DESTINATION bin)
