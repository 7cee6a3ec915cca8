add_executable(muitare-canbus main.cpp)
target_link_libraries(muitare-canbus PRIVATE muitare_bus)
muitare_embedded(muitare-canbus)
