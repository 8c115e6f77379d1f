# omnislam-budget-manager: the DDS shell around fusion/budget (BudgetNode
# holds the message logic so that tests and the in-process pipeline run it too).
add_library(omnislam_budget_node STATIC budget_node.cpp)
add_library(omnislam::budget_node ALIAS omnislam_budget_node)
target_include_directories(omnislam_budget_node PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omnislam_budget_node PUBLIC omnislam::budget omnislam::msg omnislam::camera PRIVATE fmt::fmt)

add_executable(omnislam-budget-manager main.cpp)
target_link_libraries(omnislam-budget-manager PRIVATE omnislam::budget_node omnislam::transport CLI11::CLI11)
