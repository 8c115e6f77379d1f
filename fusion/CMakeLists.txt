# fusion/: see README.md in this folder.
