# bench_budget: ms per frame of the budget manager, 5 cameras x 2000 candidates (goal <= 1 ms);
# with DDS (the message classes) also the whole BudgetNode.
add_executable(bench_budget bench_budget.cpp)
target_include_directories(bench_budget PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(bench_budget PRIVATE omnislam::budget)
if(OMNISLAM_WITH_DDS)
  target_compile_definitions(bench_budget PRIVATE OMNISLAM_BENCH_NODE=1)
  target_link_libraries(bench_budget PRIVATE omnislam::budget_node)
endif()
