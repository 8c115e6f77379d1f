# test_budget: fusion/budget (config, sphere grid, policy, selection, de-duplication).
add_executable(test_budget test_budget.cpp)
target_include_directories(test_budget PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(test_budget PRIVATE OMNISLAM_DOCS_DIR="${PROJECT_SOURCE_DIR}/docs")
target_link_libraries(test_budget PRIVATE omnislam::budget GTest::gtest_main)
gtest_discover_tests(test_budget PROPERTIES LABELS unit)

if(OMNISLAM_WITH_DDS)
  # test_budget_node: BudgetNode in-process (messages, frame assembly, counters, warnings).
  add_executable(test_budget_node test_node.cpp)
  target_include_directories(test_budget_node PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(test_budget_node PRIVATE omnislam::budget_node GTest::gtest_main)
  gtest_discover_tests(test_budget_node PROPERTIES LABELS unit)
endif()

if(OMNISLAM_WITH_DDS)
  # test_budget_service: omnislam-budget-manager over DDS == BudgetNode in-process (domains 110-111).
  add_executable(test_budget_service test_service.cpp)
  target_include_directories(test_budget_service PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(test_budget_service PRIVATE
    OMNISLAM_DEPLOY_DIR="${PROJECT_SOURCE_DIR}/deploy"
    OMNISLAM_BUDGET_SERVICE="$<TARGET_FILE:omnislam-budget-manager>")
  target_link_libraries(test_budget_service PRIVATE omnislam::budget_node omnislam::msg_rig omnislam::transport GTest::gtest_main)
  add_dependencies(test_budget_service omnislam-budget-manager)
  gtest_discover_tests(test_budget_service PROPERTIES LABELS multiprocess RUN_SERIAL TRUE TIMEOUT 180)
endif()

if(OMNISLAM_WITH_DDS)
  # test_budget_sim: simulator (ladybug5 x 0.25) + Tracker per camera + BudgetNode; a camera goes black.
  find_package(OpenCV REQUIRED COMPONENTS core imgproc)
  add_executable(test_budget_sim test_sim.cpp)
  target_include_directories(test_budget_sim PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(test_budget_sim PRIVATE omnislam::budget_node omnislam::tracker_shell omnislam::sim
                        GTest::gtest_main ${OpenCV_LIBS})
  gtest_discover_tests(test_budget_sim PROPERTIES LABELS unit TIMEOUT 600)
endif()
