# common/: types, camera models, geometry, config, transport interface.
add_subdirectory(core)
add_subdirectory(camera)
add_subdirectory(eval)
add_subdirectory(mcap)
if(OMNISLAM_WITH_DDS)
  add_subdirectory(msg)
  add_subdirectory(transport)
endif()
