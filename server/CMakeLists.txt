# server/: one library per room (link, mapping, merge, explore, routing, app). Each room owns its
# CMakeLists.txt and appears here once it exists.
file(GLOB _rooms LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir ${_rooms})
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
