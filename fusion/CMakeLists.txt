# fusion/: see README.md in this folder.
add_subdirectory(sim)
add_subdirectory(tracking)
