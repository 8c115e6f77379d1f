# One test executable per room, all registered with CTest.
# Labels: `unit` (fast, in-process, no network), `dds` (in-process DDS over
# loopback), `multiprocess` (spawns processes), `long` (full-resolution or
# soak runs; excluded from the CI set).
add_subdirectory(core)
add_subdirectory(camera)
add_subdirectory(eval)
add_subdirectory(tracking)
if(OMNISLAM_WITH_DDS)
  add_subdirectory(transport)
  add_subdirectory(launch)
endif()
