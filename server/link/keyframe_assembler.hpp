// Reassembles keyframes from their self-describing chunks. A keyframe is delivered when all its chunks
// arrived, or, with the chunks it has, when it waited longer than a timeout or when the agent can no
// longer be sending it (a chunk of a keyframe `agent_keyframes_held` ids newer arrived: the agent keeps
// at most that many keyframes, firmware config::kKeyframeQueue): a lost chunk loses only its points,
// never the keyframe's pose. Since session 5 the agent re-sends unacknowledged chunks, newest keyframe
// first, so a complete newer keyframe no longer means an older one is abandoned. Keyframes are
// delivered in id order per agent session (the keyframe store takes them only so): a complete one
// waits for an older incomplete one to be completed, abandoned or timed out.
//
// add() returns the receipt the agent is told (KeyframeAck): which chunks of the arriving chunk's
// 8-chunk window the server needs no more (held, or the keyframe already delivered: all of them).
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <set>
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

// What the server answers a chunk with (protocol::KeyframeAck's fields).
struct ChunkReceipt {
  AgentId agent = 0;
  uint16_t session = 0;
  uint32_t keyframe_id = 0;
  uint8_t window = 0;  // chunks 8 * window .. 8 * window + 7
  uint8_t done = 0;    // bit i: chunk 8 * window + i not needed again
};

class KeyframeAssembler {
 public:
  explicit KeyframeAssembler(double timeout_s, uint32_t agent_keyframes_held = 2)
      : timeout_s_(timeout_s), held_(agent_keyframes_held) {}

  // Takes a chunk; the receipt to acknowledge it with, or none for an inconsistent chunk (its header
  // disagrees with the keyframe's first chunk: nothing trustworthy to say).
  std::optional<ChunkReceipt> add(const protocol::KeyframeChunkView& chunk, double now_s);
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

  // Keyframe ids of one agent session already delivered: every id below `floor`, and those in `above`.
  struct Delivered {
    uint32_t floor = 0;
    std::set<uint32_t> above;
    bool newest_seen_valid = false;
    uint32_t newest_seen = 0;  // highest keyframe id any chunk of this session carried
    bool contains(uint32_t id) const { return id < floor || above.count(id) != 0; }
    void insert(uint32_t id);
  };
  static constexpr uint32_t kDeliveredWindow = 64;  // ids this far below the newest delivered are stale anyway

  Keyframe finish(const Pending& p, bool complete);

  double timeout_s_;
  uint32_t held_;
  std::map<Key, Pending> pending_;
  std::map<std::pair<AgentId, uint16_t>, Delivered> delivered_;
  AssemblerCounters counters_;
};

}  // namespace muitare::server
