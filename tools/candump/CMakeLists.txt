add_executable(muitare-candump main.cpp)
target_link_libraries(muitare-candump PRIVATE muitare_bus)
muitare_embedded(muitare-candump)
# The decoded column comes from the protocol catalog when it is part of the build.
if(TARGET muitare_protocol)
  target_link_libraries(muitare-candump PRIVATE muitare_protocol)
  target_compile_definitions(muitare-candump PRIVATE MUITARE_CANDUMP_DESCRIBE=1)
endif()
