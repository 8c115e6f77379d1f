# services/: see README.md in this folder.
if(OMNISLAM_WITH_DDS)
  add_subdirectory(sensor_replayer)
  add_subdirectory(depth_registration)
  add_subdirectory(tracker)
  add_subdirectory(pipeline)
  add_subdirectory(budget_manager)
  add_subdirectory(pose_optimiser)
endif()
