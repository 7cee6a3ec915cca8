#include "server/link/keyframe_assembler.hpp"

#include <cstring>

namespace muitare::server {
namespace {

bool same_keyframe(const protocol::KeyframeChunkHeader& a, const protocol::KeyframeChunkHeader& b) {
  return a.chunk_count == b.chunk_count && a.stamp_us == b.stamp_us &&
         std::memcmp(&a.T_A_S, &b.T_A_S, sizeof(a.T_A_S)) == 0;
}

}  // namespace

void KeyframeAssembler::add(const protocol::KeyframeChunkView& chunk, double now_s) {
  ++counters_.chunks;
  const auto& h = chunk.header;
  auto done = delivered_up_to_.find({h.agent, h.session});
  if (done != delivered_up_to_.end() && h.keyframe_id < done->second) {
    ++counters_.stale_chunks;
    return;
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
    return;
  }
  if (p.have[h.chunk_index]) {
    ++counters_.duplicate_chunks;
    return;
  }
  p.have[h.chunk_index] = true;
  ++p.have_count;
  for (size_t i = 0; i < chunk.point_count; ++i) {
    const Vec3f v = chunk.point(i);
    p.points.emplace_back(v.x, v.y, v.z);
  }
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
  // Map order is (agent, session, id): a keyframe is superseded by a complete newer one of the same
  // agent and session, so walk each agent's run backwards to know whether a newer one is complete.
  for (auto it = pending_.begin(); it != pending_.end();) {
    const auto& [agent, session, id] = it->first;
    const Pending& p = it->second;
    const bool complete = p.have_count == p.have.size();
    bool superseded = false;
    for (auto later = std::next(it); later != pending_.end(); ++later) {
      if (std::get<0>(later->first) != agent || std::get<1>(later->first) != session) break;
      if (later->second.have_count == later->second.have.size()) {
        superseded = true;
        break;
      }
    }
    if (complete || superseded || now_s - p.first_seen_s > timeout_s_) {
      ready.push_back(finish(p, complete));
      uint32_t& up_to = delivered_up_to_[{agent, session}];
      if (id + 1 > up_to) up_to = id + 1;
      it = pending_.erase(it);
    } else {
      ++it;
    }
  }
  return ready;
}

}  // namespace muitare::server
