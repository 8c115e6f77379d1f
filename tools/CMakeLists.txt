# tools/: replay, record, simulate, evaluate, CLI, benchmarks of the transport.
add_subdirectory(evaluate)
