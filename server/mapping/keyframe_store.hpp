// Keyframes of every agent, grouped into segments (one per agent session), validated on entry.
// Frames: each segment lives in its own odometry frame A_i; nothing here relates two segments.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <map>
#include <optional>
#include <vector>

#include "server/mapping/keyframe.hpp"
#include "server/mapping/segment_id.hpp"

namespace muitare::server {

// Why a keyframe was refused (each one counted by the caller).
enum class KeyframeVerdict : uint8_t {
  kAccepted,
  kEmpty,          // no finite points
  kNonFinitePose,  // NaN / inf in T_A_S, or a non-rigid rotation
  kDuplicate,      // same (agent, session, id) already stored
  kOutOfOrder,     // id not greater than the last of this session, or a session older than the current
  kBadAgent,       // agent id 0 (the server)
};
const char* to_string(KeyframeVerdict v);

struct StoredKeyframe {
  uint32_t id = 0;
  double stamp_s = 0;
  Eigen::Isometry3d T_A_S = Eigen::Isometry3d::Identity();
  std::vector<Eigen::Vector3f> points_S;  // finite points only
  double path_length_m = 0;               // odometry distance from the segment's first keyframe
  Eigen::Vector3d position_A() const { return T_A_S.translation(); }
};

struct Segment {
  SegmentId id;
  std::vector<StoredKeyframe> keyframes;  // increasing id
};

struct AddOutcome {
  KeyframeVerdict verdict = KeyframeVerdict::kAccepted;
  SegmentId segment;
  size_t index = 0;             // position of the keyframe in its segment
  bool new_segment = false;     // first keyframe of a new session (agent joined or rebooted)
  size_t dropped_points = 0;    // non-finite points removed
};

class KeyframeStore {
 public:
  AddOutcome add(const Keyframe& kf);

  const Segment* segment(SegmentId id) const;
  std::vector<SegmentId> segment_ids() const;                // every segment, ascending
  std::optional<SegmentId> current_segment(AgentId a) const;  // the agent's latest session
  size_t keyframe_count() const { return keyframe_count_; }

 private:
  std::map<SegmentId, Segment> segments_;
  std::map<AgentId, uint32_t> current_session_;
  size_t keyframe_count_ = 0;
};

// The per-agent trajectory graph: keyframes are nodes, consecutive keyframes and keyframes closer than
// link_radius_m are linked. Used to send an agent back along its own trajectory.
size_t nearest_keyframe(const Segment& segment, const Eigen::Vector3d& p_A);
// A* from keyframe index `from` to `to`; returns the indices along the path (both ends included), empty
// if either index is out of range.
std::vector<size_t> trajectory_path(const Segment& segment, size_t from, size_t to, double link_radius_m);

}  // namespace muitare::server
