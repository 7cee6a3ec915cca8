find_package(ZLIB REQUIRED)  # the CRC-32 test compares with zlib's crc32
muitare_test(test_shared_protocol
  SOURCES crc32_test.cpp messages_test.cpp keyframe_codec_test.cpp path_codec_test.cpp isotp_test.cpp
  LIBS muitare_protocol ZLIB::ZLIB)
target_include_directories(test_shared_protocol PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
