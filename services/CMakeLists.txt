# services/: see README.md in this folder.
