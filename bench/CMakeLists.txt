# bench/: benchmarks that print numbers and ratios (never run as tests).
add_subdirectory(camera)
add_subdirectory(sim)
add_subdirectory(mcap)
add_subdirectory(depth)
add_subdirectory(estimation)
add_subdirectory(tracking)
add_subdirectory(budget)
