# omnislam: the headless CLI client (docs/cli.md).
add_library(omnislam_cli_describe STATIC describe.cpp)
target_include_directories(omnislam_cli_describe PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omnislam_cli_describe PUBLIC omnislam::msg fmt::fmt)

add_executable(omnislam-cli main.cpp)
set_target_properties(omnislam-cli PROPERTIES OUTPUT_NAME omnislam)
target_link_libraries(omnislam-cli PRIVATE omnislam_cli_describe omnislam::transport CLI11::CLI11)
install(TARGETS omnislam-cli RUNTIME DESTINATION bin)
