find_package(ZLIB REQUIRED)  # the CRC-32 test compares with zlib's crc32
muitare_test(test_shared_protocol
  SOURCES crc32_test.cpp messages_test.cpp keyframe_codec_test.cpp keyframe_stream_test.cpp path_codec_test.cpp
          isotp_test.cpp
  LIBS muitare_protocol ZLIB::ZLIB)
target_include_directories(test_shared_protocol PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

# The DBC file against a real DBC reader (canmatrix under Debian's python3; skipped when absent).
add_executable(protocol_dbc_vectors dbc_vectors.cpp)
target_link_libraries(protocol_dbc_vectors PRIVATE muitare_protocol)
add_test(NAME protocol.dbc_canmatrix
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_dbc.py ${CMAKE_SOURCE_DIR}/shared/protocol/muitare.dbc
          $<TARGET_FILE:protocol_dbc_vectors>)
set_tests_properties(protocol.dbc_canmatrix PROPERTIES LABELS "shared/protocol" SKIP_RETURN_CODE 77 TIMEOUT 120)

# bench-proto: encode/decode cost per keyframe, frames and bus time per keyframe, ISO-TP CPU cost.
add_executable(bench-proto bench_proto.cpp)
target_link_libraries(bench-proto PRIVATE muitare_protocol)
target_include_directories(bench-proto PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
if(TARGET muitare_bus)  # the bus timing model (shared/bus/mem/frame_timing) gives bus time per keyframe
  target_link_libraries(bench-proto PRIVATE muitare_bus)
  target_compile_definitions(bench-proto PRIVATE MUITARE_HAVE_FRAME_TIMING)
endif()
