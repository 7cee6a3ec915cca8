# server/link: the server's CAN endpoint (registry, ISO-TP reassembly, keyframes in, paths out).
add_library(muitare_link STATIC agent_registry.cpp keyframe_assembler.cpp keyframe_stream_receiver.cpp path_delivery.cpp
  server_link.cpp)
target_link_libraries(muitare_link PUBLIC muitare_protocol Eigen3::Eigen)
