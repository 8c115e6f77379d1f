# Robustness room: bad input handed to the executables and readers as a user
# would (issue #18); each test is a row of docs/robustness.md, and
# test_catalogue.cpp checks the table against the tests. The tests spawn
# processes (some over loopback DDS, domains 171..173): labelled multiprocess
# like the other process-running tests (tests/tools, tests/cli). CTest names
# them robustness.<Suite>.<Test> (ctest -R robust).
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
add_executable(test_robustness test_robustness.cpp test_catalogue.cpp)
target_include_directories(test_robustness PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(test_robustness PRIVATE
  OMNISLAM_INPROCESS="$<TARGET_FILE:omnislam-inprocess>"
  OMNISLAM_REPLAYER="$<TARGET_FILE:omnislam-sensor-replayer>"
  OMNISLAM_RECORD="$<TARGET_FILE:omnislam-record>"
  OMNISLAM_CONVERT="$<TARGET_FILE:omnislam-convert>"
  OMNISLAM_SIMULATE="$<TARGET_FILE:omnislam-simulate>"
  OMNISLAM_CLI="$<TARGET_FILE:omnislam-cli>"
  OMNISLAM_DEPLOY_DIR="${PROJECT_SOURCE_DIR}/deploy"
  OMNISLAM_ROBUSTNESS_DOC="${PROJECT_SOURCE_DIR}/docs/robustness.md"
  OMNISLAM_ROBUSTNESS_WORK="${CMAKE_CURRENT_BINARY_DIR}/work")
target_link_libraries(test_robustness PRIVATE omnislam::dataset omnislam::camera omnislam::mcap omnislam::tracker_shell omnislam::image_wire
                      opencv_core opencv_imgcodecs GTest::gtest_main)
add_dependencies(test_robustness omnislam-inprocess omnislam-sensor-replayer omnislam-record omnislam-convert
                 omnislam-simulate omnislam-cli)
gtest_discover_tests(test_robustness TEST_PREFIX "robustness." PROPERTIES LABELS multiprocess RUN_SERIAL TRUE TIMEOUT 180)

# What fuzzing found (tests/fuzz, docs/robustness.md "Fuzzing"): in-process
# reader calls, no processes: label unit.
add_executable(test_fuzz_regressions test_fuzz_regressions.cpp)
target_include_directories(test_fuzz_regressions PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(test_fuzz_regressions PRIVATE omnislam::camera omnislam::dataset omnislam::transport
                      omnislam::tracking omnislam::budget omnislam::depth omnislam_launch omnislam::image
                      opencv_core opencv_imgcodecs GTest::gtest_main)
gtest_discover_tests(test_fuzz_regressions TEST_PREFIX "robustness." PROPERTIES LABELS unit)
