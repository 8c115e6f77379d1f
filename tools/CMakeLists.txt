# tools/: replay, record, simulate, evaluate, CLI, benchmarks of the transport.
add_subdirectory(evaluate)
if(OMNISLAM_WITH_DDS)
  add_subdirectory(bench-transport)
  add_subdirectory(dds-probe)
  add_subdirectory(launch)
  add_subdirectory(cli)
  add_subdirectory(record)
  add_subdirectory(mcap-info)
  add_subdirectory(convert)
  add_subdirectory(evaluate-depth)
  # add_subdirectory(inprocess)  # LEAD: enable after merge
endif()
add_subdirectory(simulate)
