# omnislam::geometry — multi-view geometry on unit bearings shared by the
# tracker and the estimator: essential-matrix RANSAC (8-point, angular
# error), its decomposition with cheirality. Eigen only.
add_library(omnislam_geometry STATIC bearing_ransac.cpp)
add_library(omnislam::geometry ALIAS omnislam_geometry)
target_include_directories(omnislam_geometry PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omnislam_geometry PUBLIC Eigen3::Eigen)
