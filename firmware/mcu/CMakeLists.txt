# The Cortex-M4 image of the agent firmware (a project of its own, configured by firmware/mcu/run with
# arm-none-eabi.cmake; the host build never reads this file).
cmake_minimum_required(VERSION 3.25)
project(muitare_mcu CXX)

set(ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../..)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)

set(MCU_FLAGS -mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard)
add_compile_options(${MCU_FLAGS} -O2 -g -Wall -Wextra -Werror -Wdouble-promotion -ffp-contract=off
  -fno-math-errno -ffunction-sections -fdata-sections -fno-exceptions -fno-rtti -fno-threadsafe-statics
  -fno-use-cxa-atexit)

# Heap, exceptions, RTTI and static-init guards must not appear: every entry point is wrapped to a
# symbol nobody defines, so a use fails the link naming the object that asked for it.
set(FORBIDDEN malloc _malloc_r free _free_r calloc _calloc_r realloc _realloc_r _sbrk _sbrk_r
  __cxa_throw __cxa_allocate_exception __cxa_begin_catch __gxx_personality_v0 __cxa_guard_acquire
  __cxa_atexit _Znwj _Znaj _ZnwjRKSt9nothrow_t _ZnajRKSt9nothrow_t)
set(WRAPS "")
foreach(sym ${FORBIDDEN})
  list(APPEND WRAPS "-Wl,--wrap=${sym}")
endforeach()

set(CORE
  ${ROOT}/firmware/core/agent.cpp
  ${ROOT}/firmware/core/follow/path_follower.cpp
  ${ROOT}/firmware/core/link/server_link.cpp
  ${ROOT}/firmware/core/safety/blocked_recovery.cpp
  ${ROOT}/firmware/core/safety/corridor.cpp
  ${ROOT}/firmware/core/safety/detour.cpp
  ${ROOT}/firmware/core/safety/obstacle_memory.cpp
  ${ROOT}/firmware/core/scan/voxel_downsampler.cpp
  ${ROOT}/firmware/core/sched/scheduler.cpp
  ${ROOT}/firmware/golden/golden_scenario.cpp)
file(GLOB PROTOCOL CONFIGURE_DEPENDS ${ROOT}/shared/protocol/*.cpp)
list(FILTER PROTOCOL EXCLUDE REGEX "describe\\.cpp$")  # human-readable dumps: host tools only

add_executable(muitare-mcu.elf
  main.cpp startup.cpp semihosting.cpp systick_ticks.cpp assert_mcu.cpp no_heap.cpp ${CORE} ${PROTOCOL})
target_include_directories(muitare-mcu.elf PRIVATE ${ROOT})
target_link_options(muitare-mcu.elf PRIVATE ${MCU_FLAGS} --specs=nano.specs -nostartfiles
  -T${CMAKE_CURRENT_SOURCE_DIR}/linker.ld -Wl,--gc-sections -Wl,-Map=${CMAKE_BINARY_DIR}/muitare-mcu.map
  -Wl,--print-memory-usage ${WRAPS})
set_target_properties(muitare-mcu.elf PROPERTIES LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/linker.ld)
