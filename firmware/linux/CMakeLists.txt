# firmware/linux/: the agent core as a Linux process (muitare-agent) and its Linux ports: the VLP-16
# UDP lidar source and the agent's timing line (a library, so tests reach them). Included from firmware/CMakeLists.txt.
add_library(muitare_agent_linux STATIC vlp16_udp_source.cpp timing_line.cpp)
muitare_embedded(muitare_agent_linux)
target_link_libraries(muitare_agent_linux PUBLIC muitare_firmware muitare_sensor)

if(TARGET muitare_bus)
  add_executable(muitare-agent main.cpp)
  target_link_libraries(muitare-agent PRIVATE muitare_agent_linux muitare_firmware muitare_protocol muitare_bus)
endif()
