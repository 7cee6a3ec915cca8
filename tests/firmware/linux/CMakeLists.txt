# Tests of firmware/linux/ (muitare-agent's Linux ports): the VLP-16 UDP source over loopback, and the
# hardware-in-loop lidar path end to end (simulator -> emitter -> UDP -> source) when the simulator is built.
muitare_test(test_fw_linux SOURCES vlp16_udp_source_test.cpp split_port_test.cpp agent_can_filter_test.cpp timing_line_test.cpp
  LIBS muitare_agent_linux muitare_bus)

if(TARGET muitare_sim)
  if(TARGET muitare_sim_vlp16)
    muitare_test(test_fw_linux_hil_input SOURCES vlp16_hil_input_test.cpp
      LIBS muitare_agent_linux muitare_sim_vlp16)
  else()  # sim/hil's CMakeLists.txt does not build the emitter library yet: compile its file here
    muitare_test(test_fw_linux_hil_input SOURCES vlp16_hil_input_test.cpp ${CMAKE_SOURCE_DIR}/sim/hil/vlp16_emitter.cpp
      LIBS muitare_agent_linux muitare_sim muitare_sensor)
  endif()
endif()
