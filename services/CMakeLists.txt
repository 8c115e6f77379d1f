# services/: see README.md in this folder.
if(OMNISLAM_WITH_DDS)
  add_subdirectory(tracker)
endif()
