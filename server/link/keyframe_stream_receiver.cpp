#include "server/link/keyframe_stream_receiver.hpp"

#include <cstring>

namespace muitare::server {

namespace proto = muitare::protocol;

namespace {

bool same_head(const proto::KeyframeChunkHeader& a, const proto::KeyframeChunkHeader& b) {
  return a.chunk_count == b.chunk_count && a.stamp_us == b.stamp_us && std::memcmp(&a.T_A_S, &b.T_A_S, sizeof(a.T_A_S)) == 0;
}

}  // namespace

void KeyframeStreamReceiver::add(const can::Frame& f, const Emit& emit) {
  proto::KeyframeStreamFrame frame;
  if (proto::decode_keyframe_stream(f, frame) != Status::kOk) {
    ++counters_.bad_frames;
    return;
  }
  const auto& h = frame.chunk.header;
  const Key key{h.agent, h.session, h.keyframe_id};
  if (frame.head) {
    ++counters_.heads;
    auto known = heads_.find(key);
    if (known != heads_.end() && !same_head(known->second, h)) {
      ++counters_.inconsistent_heads;  // the first one stands (the assembler would refuse the other anyway)
      return;
    }
    remember_head(key, h);
    emit(frame.chunk);
    auto w = waiting_.find(key);
    if (w == waiting_.end()) return;
    const std::vector<can::Frame> held = std::move(w->second);
    waiting_.erase(w);
    waiting_count_ -= held.size();
    for (const can::Frame& raw : held) {
      proto::KeyframeStreamFrame data;
      if (proto::decode_keyframe_stream(raw, data) == Status::kOk) emit_data(h, data, emit);
    }
    return;
  }
  ++counters_.data_frames;
  auto head = heads_.find(key);
  if (head != heads_.end()) {
    emit_data(head->second, frame, emit);
    return;
  }
  if (waiting_count_ >= max_waiting_) {
    ++counters_.dropped_waiting;
    return;
  }
  ++counters_.waited_for_head;
  waiting_[key].push_back(f);
  ++waiting_count_;
}

void KeyframeStreamReceiver::emit_data(const proto::KeyframeChunkHeader& head, proto::KeyframeStreamFrame frame,
                                       const Emit& emit) {
  if (frame.chunk.header.chunk_index >= head.chunk_count) {
    ++counters_.inconsistent_frames;
    return;
  }
  const uint16_t index = frame.chunk.header.chunk_index;
  frame.chunk.header = head;
  frame.chunk.header.chunk_index = index;
  emit(frame.chunk);
}

// Keeps the newest heads_kept_ heads of the agent session. Frames waiting for a head that many ids
// older than the newest will never be completed (the agent no longer holds that keyframe): they go.
void KeyframeStreamReceiver::remember_head(const Key& key, const proto::KeyframeChunkHeader& head) {
  heads_[key] = head;
  const auto& [agent, session, id] = key;
  auto first = heads_.lower_bound(Key{agent, session, 0});
  const auto last = heads_.upper_bound(Key{agent, session, UINT32_MAX});
  size_t n = static_cast<size_t>(std::distance(first, last));
  const uint32_t newest = std::get<2>(std::prev(last)->first);
  for (; n > heads_kept_; --n) first = heads_.erase(first);
  for (auto w = waiting_.lower_bound(Key{agent, session, 0}); w != waiting_.end();) {
    const auto& [wa, ws, wid] = w->first;
    if (wa != agent || ws != session || wid + heads_kept_ > newest) break;
    counters_.dropped_waiting += w->second.size();
    waiting_count_ -= w->second.size();
    w = waiting_.erase(w);
  }
}

}  // namespace muitare::server
