# One test executable per room, all registered with CTest.
# Labels: `unit` (fast, in-process, no network), `dds` (in-process DDS over
# loopback), `multiprocess` (spawns processes), `long` (full-resolution or
# soak runs; excluded from the CI set).
add_subdirectory(core)
add_subdirectory(camera)
add_subdirectory(eval)
add_subdirectory(mcap)
add_subdirectory(estimation)
add_subdirectory(tracking)
if(OMNISLAM_WITH_DDS)
  add_subdirectory(transport)
  add_subdirectory(dataset)
  add_subdirectory(replay)
  add_subdirectory(launch)
  add_subdirectory(cli)
  add_subdirectory(deploy)
  add_subdirectory(tools)
  add_subdirectory(integration)
endif()
add_subdirectory(sim)
add_subdirectory(depth)
add_subdirectory(budget)
add_subdirectory(optimiser)
