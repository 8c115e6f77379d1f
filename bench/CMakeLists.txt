# bench/: benchmarks that print numbers and ratios (never run as tests).
add_subdirectory(camera)
add_subdirectory(tracking)
