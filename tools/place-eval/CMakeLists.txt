# muitare-place-eval: place-recognition precision-recall on simulated trajectories with revisits, per world.
if(TARGET muitare_sim OR EXISTS ${CMAKE_SOURCE_DIR}/sim/CMakeLists.txt)
  add_executable(muitare-place-eval main.cpp)
  target_link_libraries(muitare-place-eval PRIVATE muitare_merge muitare_registration muitare_report muitare_sim)
endif()
