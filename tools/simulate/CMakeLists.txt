# omnislam-simulate: renders a rig (preset or rig YAML) driving through a
# procedural world and writes an EuRoC/Kalibr dataset folder with ground truth.
add_executable(omnislam-simulate main.cpp)
target_link_libraries(omnislam-simulate PRIVATE omnislam::sim omnislam::core CLI11::CLI11 fmt::fmt)
install(TARGETS omnislam-simulate RUNTIME DESTINATION bin)
