# fusion/: see README.md in this folder.
add_subdirectory(sim)
add_subdirectory(depth)
add_subdirectory(estimation)
add_subdirectory(tracking)
add_subdirectory(budget)
