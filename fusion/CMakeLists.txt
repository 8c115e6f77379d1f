# fusion/: see README.md in this folder.
add_subdirectory(tracking)
