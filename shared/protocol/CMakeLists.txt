# The CAN protocol: identifiers, single-frame messages, ISO-TP, keyframe and path codecs.
# Embedded style (no exceptions, RTTI or heap): it also builds into the Cortex-M4 firmware.
add_library(muitare_protocol STATIC
  crc32.cpp
  messages.cpp
  describe.cpp
  isotp.cpp
  keyframe_codec.cpp
  keyframe_stream.cpp
  path_codec.cpp)
target_link_libraries(muitare_protocol PUBLIC muitare_shared_core)
muitare_embedded(muitare_protocol)
