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
