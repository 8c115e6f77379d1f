# test_image: omnislam::image against OpenCV's cv::imdecode (the reference).
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)

add_executable(test_image test_decode_gray.cpp)
target_include_directories(test_image PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(test_image PRIVATE omnislam::image GTest::gtest_main ${OpenCV_LIBS})
gtest_discover_tests(test_image PROPERTIES LABELS unit)
