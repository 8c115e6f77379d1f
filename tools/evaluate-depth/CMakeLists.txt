# omnislam-evaluate-depth: recorded feature depths vs simulator ground truth.
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
add_executable(omnislam-evaluate-depth main.cpp)
target_include_directories(omnislam-evaluate-depth PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(omnislam-evaluate-depth PRIVATE omnislam::mcap omnislam::msg opencv_core opencv_imgcodecs
  CLI11::CLI11 nlohmann_json::nlohmann_json fmt::fmt)
install(TARGETS omnislam-evaluate-depth RUNTIME DESTINATION bin)
