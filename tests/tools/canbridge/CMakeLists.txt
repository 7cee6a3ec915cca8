# Tests of muitare-canbridge (tools/canbridge): the cannelloni codec, and the tool itself on loopback.
muitare_test(test_tools_canbridge
  SOURCES cannelloni_codec_test.cpp bridge_process_test.cpp
  LIBS muitare_canbridge muitare_bus)
add_dependencies(test_tools_canbridge muitare-canbridge muitare-canbus)
