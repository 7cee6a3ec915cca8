# Tests of firmware/ (mirrors firmware/core). The MCU golden-vector test runs firmware/mcu/run.
muitare_test(test_fw_core
  SOURCES
    core/voxel_downsampler_test.cpp
    core/path_follower_test.cpp
    core/scheduler_test.cpp
    core/keyframe_test.cpp
    core/fw_math_test.cpp
  LIBS muitare_firmware muitare_protocol)
muitare_embedded(test_fw_core)

# The CAN drive's 3D odometry (wheel odometry + the drive board's attitude) on constructed inputs.
muitare_test(test_fw_drive SOURCES core/drive_odometry_test.cpp core/drive_heading_test.cpp LIBS muitare_firmware muitare_protocol Eigen3::Eigen)
muitare_embedded(test_fw_drive)

# The safety layer: corridor, obstacle memory, recovery, and agents in a ray-cast box world.
muitare_test(test_fw_safety SOURCES core/safety_test.cpp LIBS muitare_firmware muitare_protocol)
muitare_embedded(test_fw_safety)

# The whole agent against a fake server; its own binary because it interposes malloc.
muitare_test(test_fw_agent
  SOURCES core/agent_test.cpp support/malloc_counter.cpp
  LIBS muitare_firmware muitare_protocol)

# Golden vectors on the host and (when the ARM toolchain and QEMU are there) on the Cortex-M4 image.
muitare_test(test_fw_golden SOURCES golden_test.cpp LIBS muitare_firmware_golden muitare_protocol TIMEOUT 900)
muitare_embedded(test_fw_golden)  # the scenario is built without RTTI; UBSan vptr checks need it to match

# The agent on the simulator's in-process bus.
if(TARGET muitare_bus)
  muitare_test(test_fw_membus SOURCES core/agent_membus_test.cpp LIBS muitare_firmware muitare_protocol muitare_bus)
  muitare_embedded(test_fw_membus)
endif()

# firmware/linux/ (muitare-agent's Linux ports) has its own folder.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/linux/CMakeLists.txt)
  add_subdirectory(linux)
endif()
