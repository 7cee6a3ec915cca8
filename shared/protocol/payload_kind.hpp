// The first two bytes of every ISO-TP payload: what it is and its format version, so a receiver can
// dispatch a reassembled message without knowing in advance what the peer sent.
#pragma once

#include <cstddef>
#include <cstdint>

namespace muitare::protocol {

enum class PayloadKind : uint8_t {
  kKeyframeChunk = 0x01,  // keyframe_codec.hpp, agent -> server
  kPath = 0x02,           // path_codec.hpp, server -> agent
};

// The kind byte of a payload (kMalformed-free peek: returns false when there is no byte).
inline bool peek_payload_kind(const uint8_t* data, size_t len, PayloadKind* kind) {
  if (data == nullptr || len < 2) return false;
  *kind = static_cast<PayloadKind>(data[0]);
  return true;
}

}  // namespace muitare::protocol
