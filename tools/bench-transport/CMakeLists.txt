add_executable(omnislam-bench-transport main.cpp)
target_include_directories(omnislam-bench-transport PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(omnislam-bench-transport PRIVATE OMNISLAM_DEPLOY_DIR="${PROJECT_SOURCE_DIR}/deploy"
  OMNISLAM_SECURITY_INIT="${PROJECT_SOURCE_DIR}/tools/security-init")
target_link_libraries(omnislam-bench-transport PRIVATE omnislam::transport CLI11::CLI11)
