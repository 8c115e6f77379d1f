# tools/: replay, record, simulate, evaluate, CLI, benchmarks of the transport.
add_subdirectory(evaluate)
if(OMNISLAM_WITH_DDS)
  add_subdirectory(bench-transport)
  add_subdirectory(dds-probe)
  add_subdirectory(launch)
endif()
