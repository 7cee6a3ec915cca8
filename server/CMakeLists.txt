# server/: one library per room (link, mapping, merge, explore, routing, app). Each room owns its
# CMakeLists.txt and appears here once it exists.
muitare_add_subfolders()
