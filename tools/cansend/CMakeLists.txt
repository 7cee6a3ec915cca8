add_executable(muitare-cansend main.cpp)
target_link_libraries(muitare-cansend PRIVATE muitare_bus)
muitare_embedded(muitare-cansend)
