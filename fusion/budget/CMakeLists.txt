# omnislam::budget — the feature-budget manager (pure C++, no DDS, no message types).
add_library(omnislam_budget STATIC
  budget_config.cpp
  sphere_grid.cpp
  budget_manager.cpp
)
add_library(omnislam::budget ALIAS omnislam_budget)
target_include_directories(omnislam_budget PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omnislam_budget
  PUBLIC omnislam::core Eigen3::Eigen
  PRIVATE yaml-cpp fmt::fmt)
