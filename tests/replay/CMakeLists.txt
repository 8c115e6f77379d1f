# Replay room: the sensor replayer in-process (dds) and replayer -> recorder
# across processes and vendors (multiprocess).
set(OMNISLAM_DEPLOY_DIR ${PROJECT_SOURCE_DIR}/deploy)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)

add_executable(test_replay_record test_replay_record.cpp)
target_include_directories(test_replay_record PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(test_replay_record PRIVATE
  OMNISLAM_DEPLOY_DIR="${OMNISLAM_DEPLOY_DIR}"
  OMNISLAM_REPLAYER="$<TARGET_FILE:omnislam-sensor-replayer>"
  OMNISLAM_RECORDER="$<TARGET_FILE:omnislam-record>"
  OMNISLAM_NODE="${NODE_EXECUTABLE}"
  OMNISLAM_MCAP_VALIDATOR="${CMAKE_BINARY_DIR}/tests/mcap/validator/validate.js")
target_link_libraries(test_replay_record PRIVATE omnislam::dataset nlohmann_json::nlohmann_json
                      GTest::gtest_main ${OpenCV_LIBS})
add_dependencies(test_replay_record omnislam-sensor-replayer omnislam-record)
gtest_discover_tests(test_replay_record PROPERTIES LABELS multiprocess RUN_SERIAL TRUE TIMEOUT 240
                     FIXTURES_REQUIRED mcap_npm)

add_executable(test_replayer test_replayer.cpp)
target_include_directories(test_replayer PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(test_replayer PRIVATE OMNISLAM_DEPLOY_DIR="${OMNISLAM_DEPLOY_DIR}")
target_link_libraries(test_replayer PRIVATE omnislam::replayer GTest::gtest_main ${OpenCV_LIBS})
gtest_discover_tests(test_replayer PROPERTIES LABELS dds RUN_SERIAL TRUE TIMEOUT 120)

# A replay that lasts a moment is seen whole (calibration, image and scan
# writers, the calibration itself) by a client started with it (issue #18):
# the replayer process and an in-process watcher, both vendors (domains 200-201, or OMNISLAM_DOMAIN_ID and the next).
add_executable(test_short_replay test_short_replay.cpp)
target_include_directories(test_short_replay PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(test_short_replay PRIVATE
  OMNISLAM_DEPLOY_DIR="${OMNISLAM_DEPLOY_DIR}"
  OMNISLAM_REPLAYER="$<TARGET_FILE:omnislam-sensor-replayer>")
target_link_libraries(test_short_replay PRIVATE omnislam::transport omnislam::camera GTest::gtest_main ${OpenCV_LIBS})
add_dependencies(test_short_replay omnislam-sensor-replayer)
gtest_discover_tests(test_short_replay PROPERTIES LABELS multiprocess RUN_SERIAL TRUE TIMEOUT 120)
