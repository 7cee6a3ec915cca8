# tools/: one folder per command-line tool, each with its own CMakeLists.txt.
muitare_add_subfolders()
