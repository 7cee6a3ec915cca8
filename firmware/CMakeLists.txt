# firmware/: the agent firmware. The core library is the same code the simulator links (one Agent per
# robot), muitare-agent runs on Linux, and firmware/mcu/ builds it for a Cortex-M4 with its own toolchain
# (firmware/mcu/run, not part of this host build).
add_library(muitare_firmware STATIC
  core/agent.cpp
  core/follow/path_follower.cpp
  core/link/server_link.cpp
  core/safety/blocked_recovery.cpp
  core/safety/corridor.cpp
  core/safety/detour.cpp
  core/safety/obstacle_memory.cpp
  core/scan/voxel_downsampler.cpp
  core/sched/scheduler.cpp
)
muitare_embedded(muitare_firmware)
target_link_libraries(muitare_firmware PUBLIC muitare_shared_core)
# The protocol library (shared/protocol) provides the codecs and ISO-TP.
foreach(lib muitare_protocol muitare_shared_protocol)
  if(TARGET ${lib})
    target_link_libraries(muitare_firmware PUBLIC ${lib})
  endif()
endforeach()

# Golden vectors: the same deterministic scenario runs here and in the Cortex-M4 image.
add_library(muitare_firmware_golden STATIC golden/golden_scenario.cpp)
muitare_embedded(muitare_firmware_golden)
target_link_libraries(muitare_firmware_golden PUBLIC muitare_firmware)
add_executable(fw-golden golden/golden_main.cpp)
target_link_libraries(fw-golden PRIVATE muitare_firmware_golden)

# bench-fw: host figures, then the MCU ones through firmware/mcu/run.
add_executable(bench-fw bench/bench_fw.cpp)
target_link_libraries(bench-fw PRIVATE muitare_firmware muitare_protocol)
target_compile_definitions(bench-fw PRIVATE MUITARE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

# muitare-agent: the core as a Linux process on a SocketCAN or userspace bus, with its VLP-16 lidar
# source (firmware/linux/CMakeLists.txt).
add_subdirectory(linux)
