# test_budget: fusion/budget (config, sphere grid, policy, selection, de-duplication).
add_executable(test_budget test_budget.cpp)
target_include_directories(test_budget PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(test_budget PRIVATE OMNISLAM_DOCS_DIR="${PROJECT_SOURCE_DIR}/docs")
target_link_libraries(test_budget PRIVATE omnislam::budget GTest::gtest_main)
gtest_discover_tests(test_budget PROPERTIES LABELS unit)
