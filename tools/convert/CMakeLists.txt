# omnislam-convert: EuRoC/KITTI folder <-> MCAP; --foxglove: a recording plus
# the live view's Foxglove channels (foxglove.cpp, with the bridge's converter).
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
add_executable(omnislam-convert main.cpp foxglove.cpp)
target_include_directories(omnislam-convert PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(omnislam-convert PRIVATE omnislam::dataset omnislam::image_wire omnislam::live CLI11::CLI11
                      ${OpenCV_LIBS})
install(TARGETS omnislam-convert RUNTIME DESTINATION bin)
