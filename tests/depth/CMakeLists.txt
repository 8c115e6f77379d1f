# test_depth: LiDAR depth registration (closed-form geometry, de-skew, index,
# config, bad input, real-data leave-one-out on ../shared/data).
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs features2d)

add_executable(test_depth
  test_synthetic.cpp
  test_core.cpp
  test_real_data.cpp
)
target_include_directories(test_depth PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(test_depth PRIVATE omnislam::depth GTest::gtest_main nlohmann_json::nlohmann_json ${OpenCV_LIBS})
target_link_libraries(test_depth PRIVATE omnislam::test_data)
gtest_discover_tests(test_depth PROPERTIES LABELS unit)

if(OMNISLAM_WITH_DDS)
  # test_depth_node: the service logic in-process (messages, counters, warnings).
  add_executable(test_depth_node test_node.cpp)
  target_include_directories(test_depth_node PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(test_depth_node PRIVATE omnislam::depth_node GTest::gtest_main)
  gtest_discover_tests(test_depth_node PROPERTIES LABELS unit)
endif()

if(OMNISLAM_WITH_DDS)
  # test_depth_service: omnislam-depth-registration over DDS == DepthNode in-process (domains 100-101;
  # OMNISLAM_DOMAIN_ID=N: N and N+1, tests/transport/loopback.hpp test_domain).
  add_executable(test_depth_service test_service.cpp)
  target_include_directories(test_depth_service PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(test_depth_service PRIVATE
    OMNISLAM_DEPLOY_DIR="${PROJECT_SOURCE_DIR}/deploy"
    OMNISLAM_DEPTH_SERVICE="$<TARGET_FILE:omnislam-depth-registration>")
  target_link_libraries(test_depth_service PRIVATE omnislam::depth_node omnislam::transport GTest::gtest_main)
  add_dependencies(test_depth_service omnislam-depth-registration)
  gtest_discover_tests(test_depth_service PROPERTIES LABELS multiprocess RUN_SERIAL TRUE TIMEOUT 180)
endif()

# test_depth_sim: ground truth from the simulator (ladybug5 x 0.25, 3 frames;
# a 10 Hz LiDAR unsynchronised with 6 Hz cameras, with a clock offset);
# test_depth_sim_long: the first at full resolution, 10 frames (label long).
add_executable(test_depth_sim test_sim.cpp test_sim_unsync.cpp)
target_include_directories(test_depth_sim PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(test_depth_sim PRIVATE omnislam::depth omnislam::sim GTest::gtest_main ${OpenCV_LIBS})
gtest_discover_tests(test_depth_sim PROPERTIES LABELS unit TIMEOUT 300)
add_executable(test_depth_sim_long test_sim.cpp)
target_include_directories(test_depth_sim_long PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(test_depth_sim_long PRIVATE OMNISLAM_DEPTH_SIM_FULL=1)
target_link_libraries(test_depth_sim_long PRIVATE omnislam::depth omnislam::sim GTest::gtest_main ${OpenCV_LIBS})
gtest_discover_tests(test_depth_sim_long TEST_PREFIX long. PROPERTIES LABELS long TIMEOUT 1800)
