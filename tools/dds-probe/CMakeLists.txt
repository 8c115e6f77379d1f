# omnislam-dds-probe: one side of an end-to-end DDS check with known samples.
add_executable(omnislam-dds-probe main.cpp)
target_include_directories(omnislam-dds-probe PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(omnislam-dds-probe PRIVATE omnislam::transport CLI11::CLI11)

# A plain C client built from idl/ with idlc: what a third-party tool does.
add_executable(omnislam-pose-follower c_client/pose_follower.c)
target_link_libraries(omnislam-pose-follower PRIVATE omnislam::msgs_c m)
