# omnislam-evaluate: ATE / RPE of an estimated trajectory against a reference.
add_executable(omnislam-evaluate main.cpp)
target_link_libraries(omnislam-evaluate PRIVATE omnislam::eval omnislam::core CLI11::CLI11)
install(TARGETS omnislam-evaluate RUNTIME DESTINATION bin)
if(OMNISLAM_WITH_DDS)  # our MCAP recordings (RigPose) as EST or REF
  target_link_libraries(omnislam-evaluate PRIVATE omnislam::eval_mcap omnislam::dataset)
  target_compile_definitions(omnislam-evaluate PRIVATE OMNISLAM_EVAL_MCAP=1)
endif()
