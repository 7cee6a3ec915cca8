// The merge engine: keyframes of all agents in, sub-maps, merge events and verification requests out.
// Implements MUI-TARE's adaptive sub-map merging (paper Alg. 1-2) and the baselines smmr and trust.
//
// Use from the server main loop (link -> mapping -> merging -> exploration):
//   MergeEngine engine(config);
//   engine.add_keyframe(kf);                  // every reassembled keyframe, any agent, any order of agents
//   engine.update(now_s, poses);              // once per planning cycle, current pose of every agent in A_i
//   engine.submaps();                         // who is merged with whom, T_Mm_Ai for each member
//   engine.verification_requests();           // agents the planner must NOT explore with: follow these
//                                             // waypoints (in the agent's own frame A_k) instead
//   engine.take_events();                     // merged / verification started / finished / rejected / released
// No I/O, no threads, no clock inside: time comes in through update(now_s).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "server/mapping/keyframe.hpp"
#include "server/mapping/keyframe_store.hpp"
#include "server/mapping/segment_id.hpp"
#include "server/merge/merge_config.hpp"
#include "server/merge/overlap_refinement.hpp"

namespace muitare::server::merge {

// Current pose of an agent in its own odometry frame A_i (its latest session).
struct AgentPose {
  AgentId agent = 0;
  Eigen::Isometry3d T_A_B = Eigen::Isometry3d::Identity();  // body in A_i
};

// Why add_keyframe() refused a keyframe (each counted in MergeStats); defined with the keyframe store.
using KeyframeVerdict = server::KeyframeVerdict;

struct SubMapMember {
  SegmentId segment;
  Eigen::Isometry3d T_M_A = Eigen::Isometry3d::Identity();  // the member's frame A_i into the sub-map frame M
};

// A group of segments whose relative transforms are known. M is the frame of the anchor (lowest
// (agent, session) in the group; the anchor's T_M_A is the identity).
struct SubMap {
  uint32_t id = 0;  // stable for the lifetime of the anchor
  SegmentId anchor;
  std::vector<SubMapMember> members;  // includes the anchor
};

// Phase of a verifying agent (Alg. 2's AgentStatus).
enum class VerificationPhase : uint8_t {
  kBackToOverlap,  // follow own trajectory back to the overlap (A* on the own trajectory graph)
  kActiveMerge,    // follow the other agent's key poses, transformed by T, for the eq. 2 distance
};

// "Agent k must follow these waypoints in its own frame A_k." While an agent has a request it belongs to
// the merge engine; when the request disappears (event kAgentReleased) the planner takes it back.
struct VerificationRequest {
  uint64_t candidate = 0;
  AgentId agent = 0;
  uint32_t session = 0;
  VerificationPhase phase = VerificationPhase::kBackToOverlap;
  std::vector<Eigen::Vector3d> waypoints_A;  // in the agent's own frame A_k, in order
  double planned_distance_m = 0;              // eq. 2 estimate (kActiveMerge), path length otherwise
};

enum class CandidateState : uint8_t {
  kDetected,       // sequence matched, valid, ICP done; waiting for a free agent to verify
  kBackToOverlap,  // verifying agent returning to the overlap
  kActiveMerge,    // verifying agent repeating the other's trajectory; gain eq. 3 tracked
  kMerged,         // terminal: edge in the graph, segments in one sub-map
  kRejected,       // terminal: connection removed from G
};
const char* to_string(CandidateState s);

enum class RejectReason : uint8_t {
  kNone,
  kIcpFailed,          // ICP did not converge or too few inliers
  kLowGain,            // eq. 3 gain below threshold during active merge
  kInconsistentCycle,  // closes a cycle that disagrees with the sub-map's transforms
  kTimeout,            // the verifying agent could not reach / finish
  kNotConfirmed,       // trust: repetition found no consistent match
  kSegmentEnded,       // a member rebooted (its session ended) before the merge
  kContradicted,       // mui-tare: where T predicts an overlap, most keyframes did not match
  kUnobservable,       // mui-tare: the final ICP leaves a horizontal direction free (degenerate geometry)
};
const char* to_string(RejectReason r);

struct MergeEvent {
  enum class Kind : uint8_t {
    kCandidateDetected,
    kVerificationStarted,  // agent sent back to the overlap
    kActiveMergeStarted,   // agent reached the overlap; t0 of eq. 3
    kMerged,
    kRejected,
    kAgentReleased,        // agent handed back to exploration
    kRefined,              // a merged connection's T re-aligned over its grown overlap (T_Aa_Ab: the new one)
  };
  Kind kind = Kind::kCandidateDetected;
  double time_s = 0;
  uint64_t candidate = 0;
  SegmentId a, b;                                             // the two segments of the connection
  Eigen::Isometry3d T_Aa_Ab = Eigen::Isometry3d::Identity();  // current estimate, b's frame into a's
  double w = 0;                                               // inner connection at the event (eq. 1)
  AgentId agent = 0;                                          // verifying / released agent (0 if none)
  RejectReason reason = RejectReason::kNone;
};
const char* to_string(MergeEvent::Kind k);

// One matched keyframe pair of a candidate, for offline diagnosis (replays judged against ground truth).
struct CandidatePairView {
  size_t index_a = 0, index_b = 0;                  // keyframe positions in their segments
  Eigen::Vector3d p_a = Eigen::Vector3d::Zero();    // sensor of a's keyframe in A_a
  Eigen::Vector3d p_b = Eigen::Vector3d::Zero();    // sensor of b's keyframe in A_b
  double distance = 0;                              // Scan Context distance
  double alternative_distance = 0;                  // best distance at another place (uniqueness)
};

// Read-only view of a candidate connection, for reports and tests.
struct CandidateView {
  uint64_t id = 0;
  SegmentId a, b;
  CandidateState state = CandidateState::kDetected;
  RejectReason reason = RejectReason::kNone;
  int overlap_length = 0;        // L_ij
  double descriptor_sq_sum = 0;  // ||F_i - F_j||^2 over the overlap
  double w = 0;                  // eq. 1
  double gain = 0;               // eq. 3 (active merge only)
  Eigen::Isometry3d T_Aa_Ab = Eigen::Isometry3d::Identity();
  AgentId verifying_agent = 0;
  double verify_distance_m = 0;  // distance travelled in kBackToOverlap + kActiveMerge
  double verify_time_s = 0;
  int distinctive_pairs = 0;  // pairs that passed the uniqueness test when found (mui-tare)
  int contradictions = 0;     // negative evidence (mui-tare)
  // The history check at the latest merge decision (mui-tare): co-located keyframes outside the overlap
  // that matched / clearly did not; -1 before any decision.
  int history_agree = -1, history_disagree = -1;
  // The latest ICP of the connection (at detection, or the final one at the merge).
  bool icp_converged = false;
  double icp_inlier_ratio = 0;
  double icp_fitness = 0;
  double icp_horizontal_observability = 0;  // transform_checks.hpp, of the latest ICP
  double tilt_deg = 0;                      // roll/pitch part of T_Aa_Ab
  double pair_height_spread_m = 0;          // heights the overlap's pairs imply, largest deviation from their median
  int free_space_observed = 0;              // free-space check (free_space_check.hpp), latest
  int free_space_violations = 0;
  std::vector<CandidatePairView> pairs;     // the overlap's pairs
  // After the merge: accepted refinements over the grown overlap (T_Aa_Ab is then the latest refined one)
  // and T as merged (T_Aa_Ab itself for a connection that is not merged).
  int refinements = 0;
  int refinement_attempts = 0;
  RefinementVerdict last_refinement = RefinementVerdict::kAccepted;  // of the latest attempt (if any)
  double last_refinement_change_m = 0, last_refinement_change_deg = 0;
  int colocated_pairs = 0;  // keyframe pairs the merged T puts within refinement.colocated_radius_m
  Eigen::Isometry3d T_Aa_Ab_at_merge = Eigen::Isometry3d::Identity();
  // The latest ambiguity judgement at a merge decision (mui-tare, transform_ambiguity.hpp): how many were
  // made, whether the last found a competitor as consistent as T, the free-space violation shares
  // of T and of the best fitting competitor (-1 before any judgement; the competitor's 1 when none fits).
  int ambiguity_checks = 0;
  bool ambiguous = false;
  double ambiguity_own_share = -1, ambiguity_best_competitor_share = -1;
  struct Competitor {
    bool place = false;        // a place competitor (an alternative match's transform), else a turn
    int votes = 0;             // place: alternative matches of its group
    double turn_deg = 0;       // turn: the starting turn about the overlap's centre
    bool fits = false;         // ICP converged with inliers, observed enough, not T again
    double inlier_ratio = 0;
    double share = -1;         // free-space violation share (-1 when not judged)
    double offset_m = 0, offset_deg = 0;  // how far its T lies from the candidate's
    Eigen::Isometry3d T_Aa_Ab = Eigen::Isometry3d::Identity();  // after its ICP
  };
  std::vector<Competitor> ambiguity_competitors;
};

struct MergeStats {
  uint64_t keyframes_accepted = 0;
  uint64_t rejected_empty = 0, rejected_nonfinite = 0, rejected_duplicate = 0, rejected_out_of_order = 0,
           rejected_bad_agent = 0;
  uint64_t nonfinite_points_dropped = 0;
  uint64_t place_matches = 0;  // keyframe pairs below match_distance
  uint64_t sequences_invalid = 0;
  uint64_t candidates = 0, merges = 0, rejections = 0;
  uint64_t refinement_attempts = 0;
  uint64_t refinements = 0;  // accepted re-alignments of merged connections (overlap_refinement.hpp)
  uint64_t detections_suppressed = 0;
  uint64_t ambiguity_checks = 0;  // ambiguity judgements at merge decisions (transform_ambiguity.hpp)
  uint64_t ambiguity_holds = 0;   // ... that found T ambiguous (the merge waited)  // sequences not made candidates: a verified rejection of the same connection
};

class MergeEngine {
 public:
  explicit MergeEngine(MergeConfig config = {});
  ~MergeEngine();
  MergeEngine(const MergeEngine&) = delete;
  MergeEngine& operator=(const MergeEngine&) = delete;

  // Stores the keyframe, computes its descriptor, matches it against the other segments (new sequences,
  // extension of live candidates). A keyframe with a session newer than the agent's current one starts a
  // new segment. Refused keyframes are counted, never thrown.
  KeyframeVerdict add_keyframe(const Keyframe& kf);

  // Advances every candidate's state machine (Alg. 1-2) to time now_s. poses: current body pose of each
  // agent in its latest session's frame; agents missing from poses cannot be chosen to verify.
  void update(double now_s, const std::vector<AgentPose>& poses);

  const std::vector<SubMap>& submaps() const;  // every segment appears in exactly one sub-map
  // The sub-map holding the agent's current segment, and that segment's T_M_A; nullopt if unknown agent.
  // The pointer (like the references above) is valid until the next add_keyframe() or update().
  std::optional<std::pair<const SubMap*, Eigen::Isometry3d>> submap_of(AgentId agent) const;
  const std::vector<VerificationRequest>& verification_requests() const;
  std::vector<MergeEvent> take_events();  // returns and clears the events since the last call
  std::vector<CandidateView> candidates() const;
  const MergeStats& stats() const;
  const MergeConfig& config() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace muitare::server::merge
