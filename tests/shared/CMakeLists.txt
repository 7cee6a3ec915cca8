muitare_test(test_shared_core
  SOURCES core/fixed_vector_test.cpp core/ring_buffer_test.cpp core/pool_test.cpp core/result_test.cpp
  LIBS muitare_shared_core)

# The other rooms of shared/ (protocol, bus) have their own folders with a CMakeLists.txt each.
file(GLOB _rooms LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir ${_rooms})
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
