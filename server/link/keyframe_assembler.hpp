// Reassembles keyframes from their self-describing chunks. A keyframe is delivered when all its chunks
// arrived, or, with the chunks it has, when a newer keyframe of the same agent is complete or it waited
// longer than a timeout: a lost chunk loses only its points, never the keyframe's pose.
#pragma once

#include <cstdint>
#include <map>
#include <tuple>
#include <vector>

#include "server/mapping/keyframe.hpp"
#include "shared/protocol/keyframe_codec.hpp"

namespace muitare::server {

struct AssemblerCounters {
  uint64_t chunks = 0;
  uint64_t duplicate_chunks = 0;
  uint64_t inconsistent_chunks = 0;  // pose, count or stamp differ from the keyframe's first chunk
  uint64_t stale_chunks = 0;         // for a keyframe already delivered
  uint64_t keyframes_complete = 0;
  uint64_t keyframes_partial = 0;    // delivered with chunks missing
  uint64_t chunks_missing = 0;
};

class KeyframeAssembler {
 public:
  explicit KeyframeAssembler(double timeout_s) : timeout_s_(timeout_s) {}

  void add(const protocol::KeyframeChunkView& chunk, double now_s);
  // Delivers finished keyframes (complete, superseded or timed out), oldest first per agent.
  std::vector<Keyframe> take_ready(double now_s);
  const AssemblerCounters& counters() const { return counters_; }

 private:
  struct Pending {
    protocol::KeyframeChunkHeader header;
    std::vector<bool> have;
    size_t have_count = 0;
    std::vector<Eigen::Vector3f> points;
    double first_seen_s = 0;
  };
  using Key = std::tuple<AgentId, uint16_t, uint32_t>;  // agent, session, keyframe id

  Keyframe finish(const Pending& p, bool complete);

  double timeout_s_;
  std::map<Key, Pending> pending_;
  std::map<std::pair<AgentId, uint16_t>, uint32_t> delivered_up_to_;  // highest id delivered + 1
  AssemblerCounters counters_;
};

}  // namespace muitare::server
