# bench/: benchmarks that print numbers and ratios (never run as tests).
