# omnislam-tracker: the per-camera tracker service (thin shell around
# omnislam::tracking). The decode/convert helpers are a library so the tests
# drive exactly what the service does.
# No imgcodecs: png / jpeg images decode through omnislam::image (imgcodecs
# loads ~140 shared libraries, 41 MiB of RSS per tracker: docs/bench-pipeline.md).
find_package(OpenCV REQUIRED COMPONENTS core imgproc)

add_library(omnislam_tracker_shell STATIC image_decode.cpp feature_msg.cpp tracker_node.cpp)
add_library(omnislam::tracker_shell ALIAS omnislam_tracker_shell)
target_include_directories(omnislam_tracker_shell PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omnislam_tracker_shell PUBLIC omnislam::tracking omnislam::msg ${OpenCV_LIBS}
                      PRIVATE omnislam::dataset omnislam::image fmt::fmt)

add_executable(omnislam-tracker main.cpp)
target_link_libraries(omnislam-tracker PRIVATE omnislam::tracker_shell omnislam::transport CLI11::CLI11)
