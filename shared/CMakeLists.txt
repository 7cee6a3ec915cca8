# shared/: code common to firmware and server. Embedded style: no exceptions, no RTTI, no heap.
add_library(muitare_shared_core STATIC core/assert.cpp)
muitare_embedded(muitare_shared_core)
file(GLOB _parts LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir ${_parts})
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
