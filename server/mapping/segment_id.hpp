// A segment: the keyframes of one agent within one session (one odometry origin A_i). A reboot starts a
// new session, hence a new segment that has to be merged again. Segments are the nodes of the paper's
// factor graph G.
#pragma once

#include <compare>
#include <cstdint>

#include "server/mapping/keyframe.hpp"

namespace muitare::server {

struct SegmentId {
  AgentId agent = 0;
  uint32_t session = 0;
  auto operator<=>(const SegmentId&) const = default;
};

}  // namespace muitare::server
