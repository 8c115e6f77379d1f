# omnislam::image — PNG / JPEG decoding to 8-bit grey for the services
# (libpng and libjpeg called directly, the same calls as OpenCV's imgcodecs
# makes for IMREAD_GRAYSCALE). Debian's libopencv-imgcodecs loads ~140 shared
# libraries (GDAL, GDCM, poppler, x265, ...): 41 MiB of RSS (10 MiB PSS, 5.6 MiB
# of it private relocations) in every process that links it (docs/bench-pipeline.md,
# "Memory"). Tools and tests keep cv::imread / cv::imwrite.
find_package(OpenCV REQUIRED COMPONENTS core)
find_package(PNG REQUIRED)
find_package(JPEG REQUIRED)

add_library(omnislam_image STATIC decode_gray.cpp)
add_library(omnislam::image ALIAS omnislam_image)
target_include_directories(omnislam_image PUBLIC ${PROJECT_SOURCE_DIR} ${OpenCV_INCLUDE_DIRS})
target_link_libraries(omnislam_image PUBLIC omnislam::core opencv_core PRIVATE PNG::PNG JPEG::JPEG fmt::fmt)
