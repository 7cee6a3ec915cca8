// The server's side of the keyframe stream (shared/protocol/keyframe_stream.hpp): turns stream frames
// into the chunks KeyframeAssembler takes. A head is chunk 0 (no points); a data frame becomes chunk i
// with its head's header (pose, stamp, chunk count). A data frame that comes before its head (the head
// lost or overtaken) waits here, bounded, until the head comes; it is not acknowledged meanwhile, so the
// agent sends it again if it waits too long.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <tuple>
#include <vector>

#include "shared/can/can_frame.hpp"
#include "shared/protocol/keyframe_stream.hpp"

namespace muitare::server {

struct StreamCounters {
  uint64_t heads = 0;
  uint64_t data_frames = 0;
  uint64_t bad_frames = 0;          // failed to decode (CRC, layout, version)
  uint64_t waited_for_head = 0;     // data frames held until their head came
  uint64_t dropped_waiting = 0;     // data frames dropped: the waiting room was full, or their head never came
  uint64_t inconsistent_heads = 0;  // a second head for a keyframe that disagrees with the first
  uint64_t inconsistent_frames = 0; // a data frame whose index is beyond its head's count
};

class KeyframeStreamReceiver {
 public:
  using Emit = std::function<void(const protocol::KeyframeChunkView&)>;
  // heads_kept: heads remembered per agent session (newest ids); max_waiting: data frames held in all.
  explicit KeyframeStreamReceiver(size_t heads_kept = 16, size_t max_waiting = 1024)
      : heads_kept_(heads_kept), max_waiting_(max_waiting) {}

  // Takes one frame of type kKeyframeHead or kKeyframeData; emit() gets every chunk it completes (the
  // views point into frames that live only during the call).
  void add(const can::Frame& f, const Emit& emit);
  const StreamCounters& counters() const { return counters_; }
  size_t waiting() const { return waiting_count_; }

 private:
  using Key = std::tuple<uint8_t, uint16_t, uint32_t>;  // agent, session, keyframe id
  void emit_data(const protocol::KeyframeChunkHeader& head, protocol::KeyframeStreamFrame frame, const Emit& emit);
  void remember_head(const Key& key, const protocol::KeyframeChunkHeader& head);

  size_t heads_kept_, max_waiting_;
  std::map<Key, protocol::KeyframeChunkHeader> heads_;
  std::map<Key, std::vector<can::Frame>> waiting_;
  size_t waiting_count_ = 0;
  StreamCounters counters_;
};

}  // namespace muitare::server
