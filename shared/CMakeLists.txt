# shared/: code common to firmware and server. Embedded style: no exceptions, no RTTI, no heap.
add_library(muitare_shared_core STATIC core/assert.cpp)
muitare_embedded(muitare_shared_core)
muitare_add_subfolders()
