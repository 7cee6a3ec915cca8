#include "server/link/keyframe_assembler.hpp"

#include <cstring>
#include <iterator>

#include "shared/protocol/messages.hpp"

namespace muitare::server {
namespace {

bool same_keyframe(const protocol::KeyframeChunkHeader& a, const protocol::KeyframeChunkHeader& b) {
  return a.chunk_count == b.chunk_count && a.stamp_us == b.stamp_us &&
         std::memcmp(&a.T_A_S, &b.T_A_S, sizeof(a.T_A_S)) == 0;
}

}  // namespace

void KeyframeAssembler::Delivered::insert(uint32_t id) {
  if (id < floor) return;
  above.insert(id);
  // A gap (a keyframe never seen: dropped by the agent, every chunk lost) must not grow the set
  // forever: ids far below the newest delivered count as delivered (the agent gave them up long ago).
  const uint32_t newest = *above.rbegin();
  if (newest > kDeliveredWindow && floor < newest - kDeliveredWindow) floor = newest - kDeliveredWindow;
  while (!above.empty() && *above.begin() <= floor) {
    if (*above.begin() == floor) ++floor;
    above.erase(above.begin());
  }
}

std::optional<ChunkReceipt> KeyframeAssembler::add(const protocol::KeyframeChunkView& chunk, double now_s) {
  ++counters_.chunks;
  const auto& h = chunk.header;
  ChunkReceipt receipt{h.agent, h.session, h.keyframe_id,
                       static_cast<uint8_t>(h.chunk_index / protocol::kKeyframeAckWindowChunks), 0};
  Delivered& done = delivered_[{h.agent, h.session}];
  if (!done.newest_seen_valid || h.keyframe_id > done.newest_seen) done.newest_seen = h.keyframe_id;
  done.newest_seen_valid = true;
  if (done.contains(h.keyframe_id)) {
    ++counters_.stale_chunks;
    receipt.done = 0xFF;  // delivered already: nothing more of it is wanted
    return receipt;
  }
  const Key key{h.agent, h.session, h.keyframe_id};
  auto it = pending_.find(key);
  if (it == pending_.end()) {
    Pending p;
    p.header = h;
    p.have.assign(h.chunk_count, false);
    p.first_seen_s = now_s;
    it = pending_.emplace(key, std::move(p)).first;
  }
  Pending& p = it->second;
  if (!same_keyframe(p.header, h) || h.chunk_index >= p.have.size()) {
    ++counters_.inconsistent_chunks;
    return std::nullopt;
  }
  if (p.have[h.chunk_index]) {
    ++counters_.duplicate_chunks;
  } else {
    p.have[h.chunk_index] = true;
    ++p.have_count;
    for (size_t i = 0; i < chunk.point_count; ++i) {
      const Vec3f v = chunk.point(i);
      p.points.emplace_back(v.x, v.y, v.z);
    }
  }
  const size_t first = size_t{receipt.window} * protocol::kKeyframeAckWindowChunks;
  for (size_t b = 0; b < protocol::kKeyframeAckWindowChunks && first + b < p.have.size(); ++b)
    if (p.have[first + b]) receipt.done = static_cast<uint8_t>(receipt.done | (1u << b));
  return receipt;
}

Keyframe KeyframeAssembler::finish(const Pending& p, bool complete) {
  Keyframe k;
  k.agent = p.header.agent;
  k.id = p.header.keyframe_id;
  k.session = p.header.session;
  k.stamp_s = static_cast<double>(p.header.stamp_us) * 1e-6;
  const auto& T = p.header.T_A_S;
  k.T_A_S = Eigen::Isometry3d::Identity();
  k.T_A_S.linear() = Eigen::Quaterniond(T.q.w, T.q.x, T.q.y, T.q.z).normalized().toRotationMatrix();
  k.T_A_S.translation() = Eigen::Vector3d(T.t.x, T.t.y, T.t.z);
  k.points_S = p.points;
  if (complete) {
    ++counters_.keyframes_complete;
  } else {
    ++counters_.keyframes_partial;
    counters_.chunks_missing += p.have.size() - p.have_count;
  }
  return k;
}

std::vector<Keyframe> KeyframeAssembler::take_ready(double now_s) {
  std::vector<Keyframe> ready;
  // Map order is (agent, session, id). Keyframes go out in id order per agent session (the keyframe
  // store takes them only in order): a complete keyframe waits while an older one of its session may
  // still get a re-sent chunk, at most until that one is abandoned or times out.
  bool older_waiting = false;
  std::pair<AgentId, uint16_t> run{0, 0};
  for (auto it = pending_.begin(); it != pending_.end();) {
    const auto& [agent, session, id] = it->first;
    if (std::pair<AgentId, uint16_t>{agent, session} != run) {
      run = {agent, session};
      older_waiting = false;
    }
    const Pending& p = it->second;
    const bool complete = p.have_count == p.have.size();
    Delivered& done = delivered_[run];
    // The agent keeps its `held_` newest keyframes: a chunk of one that many ids newer means this
    // one is out of its queue and nothing more of it will come.
    const bool abandoned = done.newest_seen_valid && done.newest_seen >= id + held_;
    if (!older_waiting && (complete || abandoned || now_s - p.first_seen_s > timeout_s_)) {
      ready.push_back(finish(p, complete));
      done.insert(id);
      it = pending_.erase(it);
    } else {
      older_waiting = true;
      ++it;
    }
  }
  return ready;
}

}  // namespace muitare::server
