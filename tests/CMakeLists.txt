# tests/<part>/ mirrors the code; each part's folder has its own CMakeLists.txt.
muitare_add_subfolders()
