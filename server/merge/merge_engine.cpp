#include "server/merge/merge_engine.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <numbers>
#include <set>

#include "server/merge/inner_connection.hpp"
#include "server/merge/overlap_cloud.hpp"
#include "server/merge/overlap_refinement.hpp"
#include "server/merge/ring_key_index.hpp"
#include "server/merge/sequence_matching.hpp"
#include "server/merge/submap_graph.hpp"
#include "server/merge/transform_checks.hpp"
#include "server/registration/voxel_downsample.hpp"

namespace muitare::server::merge {

const char* to_string(MergeStrategy s) {
  switch (s) {
    case MergeStrategy::kMuiTare: return "mui-tare";
    case MergeStrategy::kSmmr: return "smmr";
    case MergeStrategy::kTrust: return "trust";
  }
  return "unknown";
}

bool parse_strategy(const char* name, MergeStrategy* out) {
  if (name == nullptr || out == nullptr) return false;
  for (auto s : {MergeStrategy::kMuiTare, MergeStrategy::kSmmr, MergeStrategy::kTrust}) {
    if (std::strcmp(name, to_string(s)) == 0) {
      *out = s;
      return true;
    }
  }
  return false;
}

const char* to_string(CandidateState s) {
  switch (s) {
    case CandidateState::kDetected: return "detected";
    case CandidateState::kBackToOverlap: return "back-to-overlap";
    case CandidateState::kActiveMerge: return "active-merge";
    case CandidateState::kMerged: return "merged";
    case CandidateState::kRejected: return "rejected";
  }
  return "unknown";
}

const char* to_string(RejectReason r) {
  switch (r) {
    case RejectReason::kNone: return "none";
    case RejectReason::kIcpFailed: return "icp-failed";
    case RejectReason::kLowGain: return "low-gain";
    case RejectReason::kInconsistentCycle: return "inconsistent-cycle";
    case RejectReason::kTimeout: return "timeout";
    case RejectReason::kNotConfirmed: return "not-confirmed";
    case RejectReason::kSegmentEnded: return "segment-ended";
    case RejectReason::kContradicted: return "contradicted";
    case RejectReason::kUnobservable: return "unobservable";
  }
  return "unknown";
}

const char* to_string(MergeEvent::Kind k) {
  switch (k) {
    case MergeEvent::Kind::kCandidateDetected: return "candidate-detected";
    case MergeEvent::Kind::kVerificationStarted: return "verification-started";
    case MergeEvent::Kind::kActiveMergeStarted: return "active-merge-started";
    case MergeEvent::Kind::kMerged: return "merged";
    case MergeEvent::Kind::kRejected: return "rejected";
    case MergeEvent::Kind::kAgentReleased: return "agent-released";
    case MergeEvent::Kind::kRefined: return "refined";
  }
  return "unknown";
}

namespace {

struct SegmentData {
  std::vector<ScanContext> descriptors;  // parallel to the segment's keyframes
  RingKeyIndex index;
  explicit SegmentData(int rings) : index(rings) {}
};

// One candidate inner connection between segment a (query side of the sequence) and segment b.
struct Candidate {
  uint64_t id = 0;
  SegmentId a, b;
  std::vector<KeyframeMatch> pairs;  // query_index in a, target_index in b
  std::set<size_t> matched_a, matched_b;
  double sq_sum = 0;
  int distinctive = 0;     // pairs that passed the uniqueness test (MergeConfig::ambiguity_margin)
  int contradictions = 0;  // predicted overlaps (through T) whose descriptors did not match
  int detected_L = 0;      // L at detection: pairs found later are confirmations of T
  int history_agree = -1, history_disagree = -1;  // the latest history check (check_history), -1 before
  Eigen::Isometry3d T_Aa_Ab = Eigen::Isometry3d::Identity();
  CandidateState state = CandidateState::kDetected;
  RejectReason reason = RejectReason::kNone;
  AgentId verifier = 0;
  SegmentId verifier_segment;
  double phase_start_s = 0;
  double verify_start_s = 0;
  double t0 = 0, w0 = 0;
  int L0 = 0;
  double gain = 0;
  double travelled_m = 0, active_travelled_m = 0, verify_time_s = 0;
  std::vector<Eigen::Vector3d> path;
  double planned_distance_m = 0;
  std::set<size_t> visited_other;  // keyframes of the other side passed during active merge
  double front_since_s = 0;        // when the look-ahead path's current first waypoint became first
  double idle_since_s = -1;        // since when the active merge has had nothing to repeat (-1: it has)
  bool handed_over = false;        // the verification already went to the other agent once
  registration::IcpResult icp;     // the latest ICP of this connection
  FreeSpaceResult free_space;      // the latest free-space check of T (mui-tare)
  bool absorbed = false;           // rejected for lack of evidence, its pairs taken over by a later candidate
  // After the merge (overlap_refinement.hpp): pairs keep being added, T is re-aligned over them.
  Eigen::Isometry3d T_at_merge = Eigen::Isometry3d::Identity();
  int refined_L = 0;    // overlap_size() when last aligned (at the merge, then at each refinement attempt)
  // Keyframe pairs (index in a, index in b) that T puts within refinement.colocated_radius_m of each
  // other: the overlap by position (the descriptor pairs are only the part Scan Context recognised).
  std::vector<std::pair<size_t, size_t>> colocated;
  std::set<size_t> colocated_b;  // b's keyframes already in `colocated` (one partner each)
  int refinements = 0;  // accepted refinements
  int refinement_attempts = 0;
  RefinementVerdict last_refinement = RefinementVerdict::kAccepted;
  double last_refinement_change_m = 0, last_refinement_change_deg = 0;
  // The latest ambiguity judgement (transform_ambiguity.hpp) and L when it was made (-1: never).
  AmbiguityResult ambiguity;
  int ambiguity_L = -1;
  int ambiguity_checks = 0;

  int L() const { return static_cast<int>(pairs.size()); }
  int overlap_size() const { return static_cast<int>(pairs.size() + colocated.size()); }
  bool live() const { return state != CandidateState::kMerged && state != CandidateState::kRejected; }
  bool involves(SegmentId s) const { return a == s || b == s; }
};

// A connection removed from G after verification: its re-detection is suppressed until `until_s`.
struct RejectedConnection {
  SegmentId a, b;
  Eigen::Isometry3d T_Aa_Ab;
  int L = 0;          // overlap length when it was rejected
  int strikes = 1;    // verified rejections of this connection so far
  double until_s = 0;
};

// Was the rejection a verdict on the evidence (the connection is false) or only a lack of it?
bool verified_rejection(RejectReason r) {
  switch (r) {
    case RejectReason::kLowGain:
    case RejectReason::kContradicted:
    case RejectReason::kNotConfirmed:
    case RejectReason::kInconsistentCycle:
    case RejectReason::kUnobservable: return true;
    case RejectReason::kNone:
    case RejectReason::kIcpFailed:
    case RejectReason::kTimeout:
    case RejectReason::kSegmentEnded: return false;
  }
  return false;
}

double path_length(const Eigen::Vector3d& from, const std::vector<Eigen::Vector3d>& path) {
  double len = 0;
  Eigen::Vector3d cur = from;
  for (const auto& p : path) {
    len += (p - cur).norm();
    cur = p;
  }
  return len;
}

// The k-th of `take` indices spread evenly over [0, n), first and last included (the middle one when take is 1).
size_t spread_index(size_t k, size_t take, size_t n) { return take > 1 ? k * (n - 1) / (take - 1) : n / 2; }

}  // namespace

struct MergeEngine::Impl {
  MergeConfig cfg;
  KeyframeStore store;
  std::map<SegmentId, SegmentData> data;
  std::map<std::pair<SegmentId, SegmentId>, SequenceTracker> trackers;  // (query, target)
  std::vector<Candidate> candidates;
  std::vector<RejectedConnection> rejected;
  std::set<std::pair<SegmentId, SegmentId>> merged_pairs;
  SubmapGraph graph;
  std::vector<SubMap> submaps;
  std::vector<VerificationRequest> requests;
  std::vector<MergeEvent> events;
  std::map<AgentId, Eigen::Vector3d> positions;  // latest body position in the agent's current frame
  MergeStats stats;
  uint64_t next_candidate = 1;
  double now_s = 0;

  explicit Impl(MergeConfig c) : cfg(std::move(c)) {}

  double w_of(const Candidate& c) const { return inner_connection(c.sq_sum, c.L(), cfg.C_w, cfg.eps); }

  const StoredKeyframe& kf(SegmentId s, size_t i) const { return store.segment(s)->keyframes[i]; }

  void emit(MergeEvent::Kind kind, const Candidate& c, AgentId agent = 0) {
    MergeEvent e;
    e.kind = kind;
    e.time_s = now_s;
    e.candidate = c.id;
    e.a = c.a;
    e.b = c.b;
    e.T_Aa_Ab = c.T_Aa_Ab;
    e.w = w_of(c);
    e.agent = agent;
    e.reason = c.reason;
    events.push_back(e);
  }

  // --- keyframes -------------------------------------------------------------------------------------

  KeyframeVerdict add_keyframe(const Keyframe& k) {
    const AddOutcome out = store.add(k);
    switch (out.verdict) {
      case KeyframeVerdict::kAccepted: ++stats.keyframes_accepted; break;
      case KeyframeVerdict::kEmpty: ++stats.rejected_empty; break;
      case KeyframeVerdict::kNonFinitePose: ++stats.rejected_nonfinite; break;
      case KeyframeVerdict::kDuplicate: ++stats.rejected_duplicate; break;
      case KeyframeVerdict::kOutOfOrder: ++stats.rejected_out_of_order; break;
      case KeyframeVerdict::kBadAgent: ++stats.rejected_bad_agent; break;
    }
    stats.nonfinite_points_dropped += out.dropped_points;
    if (out.verdict != KeyframeVerdict::kAccepted) return out.verdict;
    if (out.new_segment) {
      graph.add_segment(out.segment);
      data.emplace(out.segment, SegmentData(cfg.descriptor.rings));
      // A reboot: the agent's frame changed, so it cannot go on verifying in its old frame.
      for (auto& c : candidates) {
        if (c.live() && c.verifier == k.agent && !(c.verifier_segment == out.segment)) back_to_detected(c);
      }
      rebuild_submaps();
    }
    auto& d = data.at(out.segment);
    d.descriptors.push_back(make_scan_context(kf(out.segment, out.index).points_S, cfg.descriptor));
    d.index.add(d.descriptors.back().ring_key);
    process_new_keyframe(out.segment, out.index);
    return out.verdict;
  }

  void process_new_keyframe(SegmentId s, size_t i) {
    std::set<SegmentId> busy_pairs;
    for (auto& c : candidates) {
      if (!c.involves(s)) continue;
      if (c.state == CandidateState::kMerged && cfg.refinement.enabled) {
        // More of the merged overlap, for its refinement (the pair is never re-detected).
        try_extend(c, s, i);
        add_colocated(c, s, i);
        continue;
      }
      if (!c.live()) continue;
      busy_pairs.insert(c.a == s ? c.b : c.a);
      try_extend(c, s, i);
    }
    const ScanContext& desc = data.at(s).descriptors[i];
    for (const SegmentId other : store.segment_ids()) {
      if (other == s || busy_pairs.count(other) || merged_pairs.count({std::min(s, other), std::max(s, other)})) {
        continue;
      }
      const auto& od = data.at(other);
      if (od.descriptors.empty()) continue;
      auto& tracker = trackers.try_emplace({s, other}, cfg.max_sequence_gap).first->second;
      // Candidates: ring-key neighbours plus the continuation of open sequences (local search).
      std::set<size_t> pool;
      for (const auto& [j, d2] : od.index.nearest(desc.ring_key, static_cast<size_t>(cfg.retrieval_candidates))) {
        pool.insert(j);
      }
      for (const MatchedSequence* seq : tracker.open_at(i)) {
        const long t = static_cast<long>(seq->pairs.back().target_index);
        for (long j = t - cfg.max_sequence_gap - 1; j <= t + cfg.max_sequence_gap + 1; ++j) {
          if (j >= 0 && j < static_cast<long>(od.descriptors.size())) pool.insert(static_cast<size_t>(j));
        }
      }
      KeyframeMatch best;
      bool found = false;
      for (size_t j : pool) {
        const ScanContextMatch m = compare(desc, od.descriptors[j]);
        if (m.distance < cfg.match_distance && (!found || m.distance < best.distance)) {
          best = KeyframeMatch{i, j, m.distance, m.yaw_rad};
          found = true;
        }
      }
      if (!found) continue;
      best.alternative_distance = std::min(alternative_distance(desc, other, best.target_index),
                                           turned_distance(desc, od.descriptors[best.target_index], best.yaw_rad));
      ++stats.place_matches;
      const MatchedSequence seq = tracker.add(best);
      if (seq.length() >= cfg.min_sequence_length) {
        // A sequence suppressed by a verified rejection stays open: it may grow into stronger evidence.
        if (try_create_candidate(s, other, seq) != Detection::kSuppressed) tracker.erase_ending_with(seq.pairs.back());
      }
    }
  }

  void try_extend(Candidate& c, SegmentId s, size_t i) {
    const bool s_is_a = c.a == s;
    const SegmentId other = s_is_a ? c.b : c.a;
    const Eigen::Isometry3d T_Aother_As = s_is_a ? c.T_Aa_Ab.inverse() : c.T_Aa_Ab;
    const Eigen::Isometry3d T_Aother_Snew = T_Aother_As * kf(s, i).T_A_S;
    const Segment& os = *store.segment(other);
    const size_t j = nearest_keyframe(os, T_Aother_Snew.translation());
    if (j >= os.keyframes.size()) return;
    const double predicted_gap_m = (os.keyframes[j].position_A() - T_Aother_Snew.translation()).norm();
    if (predicted_gap_m > cfg.extension_radius_m) return;
    // Another floor is another place, whatever the descriptor says (heights are relative to the sensor).
    if (std::abs(os.keyframes[j].position_A().z() - T_Aother_Snew.translation().z()) > cfg.sequence_height_tolerance_m) return;
    if ((s_is_a ? c.matched_b : c.matched_a).count(j) || (s_is_a ? c.matched_a : c.matched_b).count(i)) return;
    // Yaw prior from the transform: T_Sj_Snew, in sectors.
    const double yaw = yaw_of(os.keyframes[j].T_A_S.inverse() * T_Aother_Snew);
    const double sector = 2.0 * std::numbers::pi / cfg.descriptor.sectors;
    const int prior = static_cast<int>(std::lround(yaw / sector));
    const ScanContext& desc = data.at(s).descriptors[i];
    const ScanContextMatch m = compare(desc, data.at(other).descriptors[j], prior, 3);
    if (m.distance >= cfg.match_distance) {
      if (predicted_gap_m <= cfg.contradiction_radius_m && m.distance >= cfg.contradiction_distance) ++c.contradictions;
      return;
    }
    ++stats.place_matches;
    const double alt = std::min(alternative_distance(desc, other, j), turned_distance(desc, data.at(other).descriptors[j], m.yaw_rad));
    add_pair(c, s_is_a ? KeyframeMatch{i, j, m.distance, m.yaw_rad, alt} : KeyframeMatch{j, i, m.distance, -m.yaw_rad, alt});
  }

  // The keyframe of `other` that lies farther than ambiguity_radius_m from keyframe `near` of `other` (in
  // other's frame) and looks most like `desc`: the best "somewhere else" (index = npos and distance 1 when
  // there is none), with the yaw of its match.
  struct AlternativeMatch {
    size_t index = std::numeric_limits<size_t>::max();
    double distance = 1.0;
    double yaw_rad = 0;
  };
  AlternativeMatch alternative_match(const ScanContext& desc, SegmentId other, size_t near) const {
    const Segment& os = *store.segment(other);
    const auto& od = data.at(other);
    const Eigen::Vector3d p_near = os.keyframes[near].position_A();
    AlternativeMatch best;
    for (const auto& [j, d2] : od.index.nearest(desc.ring_key, static_cast<size_t>(std::max(1, cfg.ambiguity_candidates)))) {
      if ((os.keyframes[j].position_A() - p_near).norm() <= cfg.ambiguity_radius_m) continue;
      const ScanContextMatch m = compare(desc, od.descriptors[j]);
      if (m.distance < best.distance) best = AlternativeMatch{j, m.distance, m.yaw_rad};
    }
    return best;
  }
  double alternative_distance(const ScanContext& desc, SegmentId other, size_t near) const {
    return alternative_match(desc, other, near).distance;
  }

  // The best distance of a pair at a yaw a quarter, half or three quarters of a turn away from its own.
  // Close to the pair's own distance means the place looks the same turned (a strip between two walls,
  // a square pillar grid, a floor with a half-turn symmetry): the pair's yaw, and with it the transform,
  // is ambiguous (the garage's 180-degree aliases), so the pair is not distinctive.
  double turned_distance(const ScanContext& query, const ScanContext& target, double yaw_rad) const {
    const int S = cfg.descriptor.sectors;
    const int shift = static_cast<int>(std::lround(yaw_rad / (2.0 * std::numbers::pi / S)));
    double best = 1.0;
    for (int k = 1; k < 4; ++k) best = std::min(best, compare(query, target, shift + k * S / 4, std::max(1, S / 30)).distance);
    return best;
  }

  bool distinctive(const KeyframeMatch& m) const { return m.alternative_distance - m.distance >= cfg.ambiguity_margin; }

  void add_pair(Candidate& c, const KeyframeMatch& m) const {
    c.pairs.push_back(m);
    c.matched_a.insert(m.query_index);
    c.matched_b.insert(m.target_index);
    c.sq_sum += m.distance * m.distance;
    if (distinctive(m)) ++c.distinctive;
  }

  bool contradicted(const Candidate& c) const {
    const int confirmed = c.L() - c.detected_L;
    return c.contradictions >= cfg.min_contradictions &&
           c.contradictions > cfg.max_contradiction_share * (c.contradictions + confirmed) &&
           contradiction_significant(c.contradictions, confirmed, cfg.contradiction_test);
  }

  // Distinctive pairs of the overlap, judged now, with everything both segments have seen since the pairs
  // were found (a place the other agent had not reached yet could not count as an alternative then): a
  // pair is unique when neither keyframe looks like another place (farther than ambiguity_radius_m) of
  // the other segment.
  int distinctive_now(const Candidate& c) const {
    int n = 0;
    for (const auto& p : c.pairs) {
      const ScanContext& da = data.at(c.a).descriptors[p.query_index];
      const ScanContext& db = data.at(c.b).descriptors[p.target_index];
      const double alt = std::min({alternative_distance(da, c.b, p.target_index), alternative_distance(db, c.a, p.query_index),
                                   turned_distance(da, db, p.yaw_rad)});
      if (alt - p.distance >= cfg.ambiguity_margin) ++n;
      if (n >= cfg.min_distinctive_pairs) break;
    }
    return n;
  }

  // T_Aa_Ab implied by each pair of the overlap (the two sensors coincide up to the pair's yaw).
  std::vector<Eigen::Isometry3d> pair_transforms(const Candidate& c) const {
    std::vector<Eigen::Isometry3d> out;
    for (const auto& p : c.pairs) {
      out.push_back(pair_transform(kf(c.a, p.query_index).T_A_S, kf(c.b, p.target_index).T_A_S, p.yaw_rad).inverse());
    }
    return out;
  }

  // Alg. 1's merge condition w >= w_thresh; mui-tare also asks for enough unique (non-aliased) pairs.
  bool merge_ready(const Candidate& c) const {
    if (w_of(c) < cfg.merge_threshold) return false;
    if (cfg.strategy != MergeStrategy::kMuiTare) return true;
    return overlap_extent_m(c) >= cfg.min_overlap_extent_m && c.distinctive >= cfg.min_distinctive_pairs &&
           distinctive_now(c) >= cfg.min_distinctive_pairs;
  }

  // How far apart the overlap's keyframes lie, the smaller of the two sides (diagonal of their bounding
  // box). L counts pairs, and an agent turning on the spot makes keyframes without new places: this is
  // the overlap's size in space.
  double overlap_extent_m(const Candidate& c) const {
    // Only pairs whose own transform agrees with T count: one stray pair must not make a small overlap large.
    std::set<size_t> in_a, in_b;
    const Eigen::Isometry3d T_Ab_Aa = c.T_Aa_Ab.inverse();
    for (const auto& p : c.pairs) {
      const Eigen::Isometry3d T = pair_transform(kf(c.a, p.query_index).T_A_S, kf(c.b, p.target_index).T_A_S, p.yaw_rad);
      if (!transforms_close(T, T_Ab_Aa, cfg.sequence_translation_tolerance_m, cfg.sequence_yaw_tolerance_rad)) continue;
      in_a.insert(p.query_index);
      in_b.insert(p.target_index);
    }
    auto extent = [&](SegmentId seg, const std::set<size_t>& idx) {
      Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
      Eigen::Vector3d hi = -lo;
      for (size_t i : idx) {
        lo = lo.cwiseMin(kf(seg, i).position_A());
        hi = hi.cwiseMax(kf(seg, i).position_A());
      }
      return idx.empty() ? 0.0 : (hi - lo).norm();
    };
    return std::min(extent(c.a, in_a), extent(c.b, in_b));
  }

  // Negative evidence over everything both segments have seen (mui-tare, at the merge decision): every
  // keyframe of b that T places within contradiction_radius_m of a keyframe of a, outside the overlap,
  // must look like it. Live contradictions only see keyframes made after the detection; this also sees
  // the places both had visited before, which an aliased T maps onto unrelated places.
  struct HistoryCheck {
    int agree = 0, disagree = 0;
  };
  HistoryCheck check_history(const Candidate& c) const {
    HistoryCheck out;
    const Segment& sa = *store.segment(c.a);
    const Segment& sb = *store.segment(c.b);
    const double sector = 2.0 * std::numbers::pi / cfg.descriptor.sectors;
    const double r2 = cfg.contradiction_radius_m * cfg.contradiction_radius_m;
    for (size_t k = 0; k < sb.keyframes.size(); ++k) {
      if (c.matched_b.count(k)) continue;
      const Eigen::Isometry3d T_Aa_Sk = c.T_Aa_Ab * sb.keyframes[k].T_A_S;
      // Judged against every keyframe of a that T places within the radius, not only the nearest: T is a
      // few tenths of a metre off away from the overlap, so the nearest by T need not be the nearest in
      // truth (a HIL run's true T, 0.59 m off, was rejected on pairs 1.3-1.4 m apart in truth). A place
      // contradicts T only when nothing a saw there looks like it.
      double best = std::numeric_limits<double>::infinity();
      bool near_matched = false;
      for (size_t j = 0; j < sa.keyframes.size(); ++j) {
        if ((sa.keyframes[j].position_A() - T_Aa_Sk.translation()).squaredNorm() > r2) continue;
        if (c.matched_a.count(j)) {
          near_matched = true;
          continue;
        }
        const int prior = static_cast<int>(std::lround(yaw_of(sa.keyframes[j].T_A_S.inverse() * T_Aa_Sk) / sector));
        best = std::min(best, compare(data.at(c.b).descriptors[k], data.at(c.a).descriptors[j], prior, 3).distance);
      }
      if (near_matched || !std::isfinite(best)) continue;  // the overlap itself, or nothing of a there
      if (best < cfg.match_distance) ++out.agree;
      if (best >= cfg.contradiction_distance) ++out.disagree;
    }
    return out;
  }
  // Free-space consistency of T over everything both segments have scanned (free_space_check.hpp).
  std::vector<ScanRef> scans_of(SegmentId s) const {
    std::vector<ScanRef> out;
    for (const auto& k : store.segment(s)->keyframes) out.push_back(ScanRef{&k.T_A_S, &k.points_S});
    return out;
  }
  FreeSpaceResult free_space_of(const Candidate& c) const {
    return check_free_space_both(scans_of(c.a), scans_of(c.b), c.T_Aa_Ab, cfg.free_space);
  }

  // Place competitors of T (transform_ambiguity.hpp): the other places the overlap's keyframes look like.
  // For each of the overlap's pairs (spread as overlap_clouds spreads them), b's keyframe's best match in a
  // and a's keyframe's best match in b farther than ambiguity_radius_m from the pair (the uniqueness test's
  // alternatives) each imply a transform; agreeing ones are grouped, and each group's clouds are the
  // keyframes its transform puts together (co-located).
  std::vector<CompetitorStart> place_competitor_starts(const Candidate& c) const {
    const AmbiguityConfig& ac = cfg.turn_ambiguity;
    std::vector<CompetitorStart> out;
    if (ac.max_place_competitors <= 0 || c.pairs.empty()) return out;
    std::vector<PlaceAlternative> alternatives;
    const size_t n = c.pairs.size();
    const size_t take = std::min(n, static_cast<size_t>(std::max(1, cfg.merge_icp_max_keyframes)));
    for (size_t k = 0; k < take; ++k) {
      const auto& p = c.pairs[spread_index(k, take, n)];
      const auto& ka = kf(c.a, p.query_index);
      const auto& kb = kf(c.b, p.target_index);
      const AlternativeMatch in_a = alternative_match(data.at(c.b).descriptors[p.target_index], c.a, p.query_index);
      if (in_a.index < store.segment(c.a)->keyframes.size()) {
        alternatives.push_back({pair_transform(kb.T_A_S, kf(c.a, in_a.index).T_A_S, in_a.yaw_rad), in_a.distance});
      }
      const AlternativeMatch in_b = alternative_match(data.at(c.a).descriptors[p.query_index], c.b, p.target_index);
      if (in_b.index < store.segment(c.b)->keyframes.size()) {
        alternatives.push_back({pair_transform(ka.T_A_S, kf(c.b, in_b.index).T_A_S, in_b.yaw_rad).inverse(), in_b.distance});
      }
    }
    for (const auto& g : group_place_alternatives(alternatives, c.T_Aa_Ab, ac)) {
      CompetitorStart start;
      start.T_Aa_Ab = g.T_Aa_Ab;
      start.votes = g.votes;
      colocated_clouds(c, g.T_Aa_Ab, ac.place_colocated_radius_m, cfg.merge_icp_max_keyframes, start.source_Ab, start.target_Aa);
      if (!start.source_Ab.empty() && !start.target_Aa.empty()) out.push_back(std::move(start));
    }
    return out;
  }
  // The clouds of the keyframe pairs that T_Aa_Ab puts within radius_m of each other, from the overlap's
  // keyframes of either side (b's onto a's nearest, a's onto b's nearest): up to max_keyframes pairs spread
  // evenly, b's keyframes as the source (in A_b), a's as the target (in A_a), each keyframe once.
  void colocated_clouds(const Candidate& c, const Eigen::Isometry3d& T_Aa_Ab, double radius_m, int max_keyframes,
                        std::vector<Eigen::Vector3f>& src, std::vector<Eigen::Vector3f>& tgt) const {
    const Segment& sa = *store.segment(c.a);
    const Segment& sb = *store.segment(c.b);
    std::vector<std::pair<size_t, size_t>> together;  // (index in a, index in b)
    for (const size_t k : c.matched_b) {
      const Eigen::Vector3d p = T_Aa_Ab * sb.keyframes[k].position_A();
      const size_t j = nearest_keyframe(sa, p);
      if (j < sa.keyframes.size() && (sa.keyframes[j].position_A() - p).norm() <= radius_m) together.emplace_back(j, k);
    }
    const Eigen::Isometry3d T_Ab_Aa = T_Aa_Ab.inverse();
    for (const size_t j : c.matched_a) {
      const Eigen::Vector3d p = T_Ab_Aa * sa.keyframes[j].position_A();
      const size_t k = nearest_keyframe(sb, p);
      if (k < sb.keyframes.size() && (sb.keyframes[k].position_A() - p).norm() <= radius_m) together.emplace_back(j, k);
    }
    clouds_of_pairs(c, together, max_keyframes, src, tgt);
  }

  bool ambiguity_judged() const {
    return cfg.strategy == MergeStrategy::kMuiTare && cfg.turn_ambiguity.enabled;
  }
  // The last judgement still stands: made, and the overlap has not grown by ambiguity_rejudge_new_pairs since.
  bool ambiguity_current(const Candidate& c) const {
    return c.ambiguity_L >= 0 && c.L() - c.ambiguity_L < std::max(1, cfg.ambiguity_rejudge_new_pairs);
  }
  // Ambiguity of T (mui-tare, at the merge decision, right after free_space_refutes() judged the same T:
  // its figures are T's own unless the judgement re-aligns T first, AmbiguityConfig::realign_own) against
  // its turns and the places its keyframes also look like; judged again once the overlap has grown. True
  // when the merge must wait.
  bool ambiguity_holds(Candidate& c) {
    if (!ambiguity_judged()) return false;
    if (!ambiguity_current(c)) {
      c.ambiguity_L = c.L();
      std::vector<Eigen::Vector3f> src, tgt;
      overlap_clouds(c, cfg.merge_icp_max_keyframes, src, tgt);
      Eigen::Vector3d centre = Eigen::Vector3d::Zero();
      for (const size_t j : c.matched_b) centre += kf(c.b, j).position_A();
      if (!c.matched_b.empty()) centre /= static_cast<double>(c.matched_b.size());
      c.ambiguity = judge_ambiguity(src, tgt, scans_of(c.a), scans_of(c.b), c.T_Aa_Ab, centre, cfg.turn_ambiguity,
                                    cfg.free_space, detection_icp_stages(), cfg.icp, &c.free_space, place_competitor_starts(c));
      ++c.ambiguity_checks;
      ++stats.ambiguity_checks;
      if (c.ambiguity.ambiguous) ++stats.ambiguity_holds;
    }
    return cfg.turn_ambiguity_gate && c.ambiguity.ambiguous;
  }
  // Held as ambiguous at this overlap already: nothing new to judge until it grows.
  bool held_ambiguous(const Candidate& c) const {
    return ambiguity_judged() && cfg.turn_ambiguity_gate && c.ambiguity.ambiguous && ambiguity_current(c);
  }
  // Updates the candidate's free-space figures; true when they refute T.
  bool free_space_refutes(Candidate& c) const {
    c.free_space = free_space_of(c);
    return c.free_space.observed >= cfg.min_free_space_observed &&
           c.free_space.violation_share() > cfg.max_free_space_violation_share;
  }

  bool history_contradicts(Candidate& c) const {
    const HistoryCheck h = check_history(c);
    c.history_agree = h.agree;
    c.history_disagree = h.disagree;
    return h.disagree >= cfg.min_contradictions && h.disagree > cfg.max_history_contradiction_share * (h.disagree + h.agree) &&
           contradiction_significant(h.disagree, h.agree, cfg.history_contradiction_test);
  }

  enum class Detection : uint8_t { kCreated, kInvalid, kSuppressed };

  // The verified rejection of this connection that still suppresses it, if any.
  const RejectedConnection* suppressing(const Candidate& c, int L) const {
    for (const auto& r : rejected) {
      const bool same = (r.a == c.a && r.b == c.b);
      const bool swapped = (r.a == c.b && r.b == c.a);
      if (!same && !swapped) continue;
      const Eigen::Isometry3d T = same ? r.T_Aa_Ab : r.T_Aa_Ab.inverse();
      if (!transforms_close(T, c.T_Aa_Ab, cfg.rejected_match_translation_m, cfg.rejected_match_rotation_rad)) continue;
      if (now_s >= r.until_s) continue;  // expired
      if (L >= cfg.rejection_override_length && L >= 2 * r.L) continue;  // much stronger evidence now
      return &r;
    }
    return nullptr;
  }

  // The earlier evidence of the same connection, rejected only for lack of it: its pairs join `c`.
  void absorb_earlier_evidence(Candidate& c) {
    for (auto& old : candidates) {
      if (old.state != CandidateState::kRejected || old.absorbed || verified_rejection(old.reason)) continue;
      const bool same = (old.a == c.a && old.b == c.b);
      const bool swapped = (old.a == c.b && old.b == c.a);
      if (!same && !swapped) continue;
      const Eigen::Isometry3d T = same ? old.T_Aa_Ab : old.T_Aa_Ab.inverse();
      if (!transforms_close(T, c.T_Aa_Ab, cfg.rejected_match_translation_m, cfg.rejected_match_rotation_rad)) continue;
      for (const auto& p : old.pairs) {
        const KeyframeMatch m = same ? p : KeyframeMatch{p.target_index, p.query_index, p.distance, -p.yaw_rad, p.alternative_distance};
        if (c.matched_a.count(m.query_index) || c.matched_b.count(m.target_index)) continue;
        add_pair(c, m);
      }
      old.absorbed = true;
    }
    std::sort(c.pairs.begin(), c.pairs.end(),
              [](const KeyframeMatch& x, const KeyframeMatch& y) { return x.query_index < y.query_index; });
  }

  Detection try_create_candidate(SegmentId s, SegmentId other, const MatchedSequence& seq) {
    const Segment& qs = *store.segment(s);
    const Segment& ts = *store.segment(other);
    std::vector<Eigen::Isometry3d> pair_T;  // T_Aother_As per pair
    for (const auto& p : seq.pairs) {
      pair_T.push_back(pair_transform(qs.keyframes[p.query_index].T_A_S, ts.keyframes[p.target_index].T_A_S, p.yaw_rad));
    }
    const double q_path = qs.keyframes[seq.pairs.back().query_index].path_length_m -
                          qs.keyframes[seq.pairs.front().query_index].path_length_m;
    const double t_path = std::abs(ts.keyframes[seq.pairs.back().target_index].path_length_m -
                                   ts.keyframes[seq.pairs.front().target_index].path_length_m);
    if (!is_match_valid(pair_T, q_path, t_path, cfg.sequence_translation_tolerance_m, cfg.sequence_yaw_tolerance_rad,
                        cfg.sequence_height_tolerance_m)) {
      ++stats.sequences_invalid;
      return Detection::kInvalid;
    }
    Candidate c;
    c.a = s;
    c.b = other;
    c.T_Aa_Ab = pair_T[pair_T.size() / 2].inverse();
    // A connection removed from G after verification is not detected again for a while (the aliased
    // place keeps matching), unless the evidence has become much stronger.
    if (suppressing(c, seq.length()) != nullptr) {
      ++stats.detections_suppressed;
      return Detection::kSuppressed;
    }
    for (const auto& p : seq.pairs) add_pair(c, p);
    absorb_earlier_evidence(c);
    c.detected_L = c.L();
    c.id = next_candidate++;
    ++stats.candidates;
    const bool icp_ok = refine_transform(c);
    candidates.push_back(std::move(c));
    Candidate& added = candidates.back();
    emit(MergeEvent::Kind::kCandidateDetected, added);
    if (!icp_ok) {
      reject(added, RejectReason::kIcpFailed);
    } else if (free_space_refutes(added) && cfg.strategy == MergeStrategy::kMuiTare) {
      reject(added, RejectReason::kContradicted);
    }
    return Detection::kCreated;
  }

  // ICP between the associated clouds (b's overlap keyframes onto a's), from the current estimate
  // (itself from the descriptor yaw). Updates T_Aa_Ab on success.
  // final: the merge's refinement, over more of the overlap and down to a finer voxel (precision).
  bool refine_transform(Candidate& c, bool final = false) {
    std::vector<Eigen::Vector3f> src, tgt;
    overlap_clouds(c, final ? cfg.merge_icp_max_keyframes : cfg.icp_max_keyframes, src, tgt);
    const auto r = registration::align_coarse_to_fine(src, tgt, c.T_Aa_Ab, final ? merge_icp_stages() : detection_icp_stages(), cfg.icp);
    c.icp = r;
    if (!r.converged || r.inlier_ratio < cfg.icp_min_inlier_ratio) return false;
    c.T_Aa_Ab = r.T_target_source;
    return true;
  }

  // The overlap's clouds for an ICP: up to max_keyframes pairs spread evenly over the overlap, b's
  // keyframes (source, in A_b) and a's (target, in A_a).
  void overlap_clouds(const Candidate& c, int max_keyframes, std::vector<Eigen::Vector3f>& src, std::vector<Eigen::Vector3f>& tgt) const {
    std::vector<std::pair<size_t, size_t>> pairs;
    pairs.reserve(c.pairs.size());
    for (const auto& p : c.pairs) pairs.emplace_back(p.query_index, p.target_index);
    clouds_of_pairs(c, pairs, max_keyframes, src, tgt);
  }
  // The clouds of keyframe pairs (index in a, index in b): up to max_keyframes pairs spread evenly, a's
  // keyframes into tgt (in A_a), b's into src (in A_b), each keyframe once.
  void clouds_of_pairs(const Candidate& c, const std::vector<std::pair<size_t, size_t>>& pairs, int max_keyframes,
                       std::vector<Eigen::Vector3f>& src, std::vector<Eigen::Vector3f>& tgt) const {
    const size_t n = pairs.size();
    if (n == 0) return;
    const size_t take = std::min(n, static_cast<size_t>(std::max(1, max_keyframes)));
    std::set<size_t> used_a, used_b;
    for (size_t k = 0; k < take; ++k) {
      const auto& [ia, ib] = pairs[spread_index(k, take, n)];
      if (used_a.insert(ia).second) {
        const auto& ka = kf(c.a, ia);
        append_points_in_frame(ka.T_A_S, ka.points_S, cfg.icp_max_point_range_m, tgt);
      }
      if (used_b.insert(ib).second) {
        const auto& kb = kf(c.b, ib);
        append_points_in_frame(kb.T_A_S, kb.points_S, cfg.icp_max_point_range_m, src);
      }
    }
  }

  std::vector<registration::IcpStage> detection_icp_stages() const {
    return {{2.0 * cfg.icp_voxel_m, 3.0 * cfg.icp.max_correspondence_m}, {cfg.icp_voxel_m, cfg.icp.max_correspondence_m}};
  }
  // The merge's schedule: the detection's, then a finer last stage with half the correspondence distance.
  std::vector<registration::IcpStage> merge_icp_stages() const {
    auto stages = detection_icp_stages();
    if (cfg.merge_icp_final_voxel_m > 0 && cfg.merge_icp_final_voxel_m < cfg.icp_voxel_m) {
      stages.push_back({cfg.merge_icp_final_voxel_m, 0.5 * cfg.icp.max_correspondence_m});
    }
    return stages;
  }

  // --- state machine ---------------------------------------------------------------------------------

  void update(double now, const std::vector<AgentPose>& poses) {
    now_s = now;
    for (const auto& p : poses) {
      if (!p.T_A_B.matrix().allFinite()) continue;
      const Eigen::Vector3d pos = p.T_A_B.translation();
      for (auto& c : candidates) {
        if (c.live() && c.verifier == p.agent) {
          const auto it = positions.find(p.agent);
          const double step = it == positions.end() ? 0.0 : (pos - it->second).norm();
          c.travelled_m += step;
          if (c.state == CandidateState::kActiveMerge) c.active_travelled_m += step;
        }
      }
      positions[p.agent] = pos;
    }
    for (auto& c : candidates) {
      if (c.live()) step(c);
      if (c.verifier != 0) c.verify_time_s = now_s - c.verify_start_s;
    }
    refine_merged();
    rebuild_requests();
  }

  std::optional<Eigen::Vector3d> position_of(AgentId agent) const {
    const auto it = positions.find(agent);
    if (it == positions.end()) return std::nullopt;
    return it->second;
  }

  bool busy(AgentId agent) const {
    return std::any_of(candidates.begin(), candidates.end(), [&](const Candidate& c) { return c.live() && c.verifier == agent; });
  }

  // Own-side overlap keyframes of a candidate for the segment `side`.
  const std::set<size_t>& overlap_of(const Candidate& c, SegmentId side) const {
    return side == c.a ? c.matched_a : c.matched_b;
  }

  // Path back to the overlap along the agent's own trajectory (A* on its trajectory graph).
  std::vector<Eigen::Vector3d> back_path(const Candidate& c, SegmentId side, const Eigen::Vector3d& pos) const {
    const Segment& seg = *store.segment(side);
    const auto& overlap = overlap_of(c, side);
    size_t goal = *overlap.begin();
    double best = std::numeric_limits<double>::infinity();
    for (size_t i : overlap) {
      const double d = (seg.keyframes[i].position_A() - pos).norm();
      if (d < best) {
        best = d;
        goal = i;
      }
    }
    const size_t start = nearest_keyframe(seg, pos);
    std::vector<Eigen::Vector3d> path;
    for (size_t i : trajectory_path(seg, start, goal, cfg.trajectory_link_radius_m)) path.push_back(seg.keyframes[i].position_A());
    if (path.empty()) path.push_back(seg.keyframes[goal].position_A());
    return path;
  }

  double distance_to_overlap(const Candidate& c, SegmentId side, const Eigen::Vector3d& pos) const {
    const Segment& seg = *store.segment(side);
    double best = std::numeric_limits<double>::infinity();
    for (size_t i : overlap_of(c, side)) best = std::min(best, (seg.keyframes[i].position_A() - pos).norm());
    return best;
  }

  // GetLookAheadPath: the other agent's key poses transformed into the verifier's frame, visited greedily
  // nearest first, until `distance` is covered. Overlap and already-passed key poses are skipped.
  std::vector<Eigen::Vector3d> lookahead_path(const Candidate& c, const Eigen::Vector3d& pos, double distance) const {
    const bool verifier_is_a = c.verifier_segment == c.a;
    const SegmentId other = verifier_is_a ? c.b : c.a;
    const Eigen::Isometry3d T_Av_Ao = verifier_is_a ? c.T_Aa_Ab : c.T_Aa_Ab.inverse();
    const Segment& os = *store.segment(other);
    const auto& overlap = verifier_is_a ? c.matched_b : c.matched_a;
    std::vector<Eigen::Vector3d> candidates_v;
    for (size_t j = 0; j < os.keyframes.size(); ++j) {
      if (overlap.count(j) || c.visited_other.count(j)) continue;
      candidates_v.push_back(T_Av_Ao * os.keyframes[j].position_A());
    }
    std::vector<bool> taken(candidates_v.size(), false);
    std::vector<Eigen::Vector3d> path;
    Eigen::Vector3d cur = pos;
    double acc = 0;
    while (acc < distance) {
      size_t best = candidates_v.size();
      double best_d = std::numeric_limits<double>::infinity();
      for (size_t k = 0; k < candidates_v.size(); ++k) {
        if (taken[k]) continue;
        const double d = (candidates_v[k] - cur).norm();
        if (d < best_d) {
          best_d = d;
          best = k;
        }
      }
      if (best == candidates_v.size()) break;
      taken[best] = true;
      acc += best_d;
      cur = candidates_v[best];
      path.push_back(cur);
    }
    return path;
  }

  void mark_visited(Candidate& c, const Eigen::Vector3d& pos) {
    const bool verifier_is_a = c.verifier_segment == c.a;
    const SegmentId other = verifier_is_a ? c.b : c.a;
    const Eigen::Isometry3d T_Av_Ao = verifier_is_a ? c.T_Aa_Ab : c.T_Aa_Ab.inverse();
    const Segment& os = *store.segment(other);
    for (size_t j = 0; j < os.keyframes.size(); ++j) {
      if ((T_Av_Ao * os.keyframes[j].position_A() - pos).norm() <= cfg.overlap_reached_radius_m) c.visited_other.insert(j);
    }
  }

  double eq2_distance(double w) const {
    const double d = travel_estimate(w, cfg.merge_threshold, cfg.C_w);
    return std::clamp(d, cfg.min_verify_distance_m, cfg.max_verify_distance_m);
  }

  void step(Candidate& c) {
    // A connection inside one sub-map closes a cycle: merge only if it agrees.
    if (graph.same_submap(c.a, c.b)) {
      const auto implied = graph.relative(c.a, c.b);
      if (implied && transforms_close(*implied, c.T_Aa_Ab, cfg.cycle_translation_tolerance_m, cfg.cycle_rotation_tolerance_rad)) {
        finish_merge(c, /*refine=*/false);
      } else {
        reject(c, RejectReason::kInconsistentCycle);
      }
      return;
    }
    if (cfg.strategy == MergeStrategy::kMuiTare && contradicted(c)) {
      reject(c, RejectReason::kContradicted);
      return;
    }
    const double w = w_of(c);
    switch (c.state) {
      case CandidateState::kDetected: {
        if (cfg.strategy == MergeStrategy::kSmmr) {
          finish_merge(c, /*refine=*/false);
          return;
        }
        if (cfg.strategy == MergeStrategy::kMuiTare && merge_ready(c) && !held_ambiguous(c)) {
          if (history_contradicts(c) || free_space_refutes(c)) {
            reject(c, RejectReason::kContradicted);
            return;
          }
          // Locally ambiguous: not a merge at once; active verification leads beyond the place (Alg. 2).
          if (!ambiguity_holds(c)) {
            finish_merge(c, /*refine=*/true);
            return;
          }
        }
        start_verification(c);
        return;
      }
      case CandidateState::kBackToOverlap: {
        const auto pos = position_of(c.verifier);
        const auto cur = store.current_segment(c.verifier);
        if (!pos || !cur || !(*cur == c.verifier_segment)) return;
        if (c.handed_over) {
          // A handed-over verification continues the first one's eq. 3 (t0, w0 kept): the other agent gets
          // the time the evidence so far has bought, not a fresh budget, so an alias is not held longer.
          c.gain = verification_gain(w, c.w0, now_s, c.t0, cfg.C_eps, cfg.gain_eps);
          if (c.gain < cfg.gain_threshold) {
            reject(c, RejectReason::kLowGain);
            return;
          }
        }
        if (distance_to_overlap(c, c.verifier_segment, *pos) <= cfg.overlap_reached_radius_m) {
          c.state = CandidateState::kActiveMerge;
          if (!c.handed_over) {
            c.t0 = now_s;
            c.w0 = w;
            c.L0 = c.L();
          }
          c.phase_start_s = now_s;
          c.planned_distance_m = cfg.strategy == MergeStrategy::kTrust ? cfg.trust_repeat_distance_m : eq2_distance(w);
          mark_visited(c, *pos);
          c.path = lookahead_path(c, *pos, c.planned_distance_m);
          c.front_since_s = now_s;
          c.idle_since_s = -1;
          c.gain = verification_gain(w, c.w0, now_s, c.t0, cfg.C_eps, cfg.gain_eps);
          emit(MergeEvent::Kind::kActiveMergeStarted, c, c.verifier);
          return;
        }
        if (now_s - c.phase_start_s > cfg.back_to_overlap_timeout_s) {
          reject(c, RejectReason::kTimeout);
          return;
        }
        c.path = back_path(c, c.verifier_segment, *pos);
        return;
      }
      case CandidateState::kActiveMerge: {
        const auto pos = position_of(c.verifier);
        if (!pos) return;
        mark_visited(c, *pos);
        if (cfg.strategy == MergeStrategy::kTrust) {
          // The fixed repetition is the whole point of this baseline: decide only once it is travelled
          // (an empty path means the other agent has no key poses to repeat yet: hold and wait).
          if (c.active_travelled_m >= cfg.trust_repeat_distance_m) {
            // Confirmed when a good share of the repeated key poses matched again.
            const double repeated = static_cast<double>(c.visited_other.size());
            const int new_pairs = c.L() - c.L0;
            if (new_pairs >= 1 && new_pairs >= cfg.trust_confirm_ratio * repeated) {
              finish_merge(c, /*refine=*/true);
            } else {
              reject(c, RejectReason::kNotConfirmed);
            }
            return;
          }
        } else {
          if (merge_ready(c) && !held_ambiguous(c)) {
            if (cfg.strategy == MergeStrategy::kMuiTare && (history_contradicts(c) || free_space_refutes(c))) {
              reject(c, RejectReason::kContradicted);
              return;
            }
            // Ambiguous: keep verifying (eq. 3 still judges the progress); judged again as the overlap grows.
            if (!ambiguity_holds(c)) {
              finish_merge(c, /*refine=*/true);
              return;
            }
          }
          c.gain = verification_gain(w, c.w0, now_s, c.t0, cfg.C_eps, cfg.gain_eps);
          if (c.gain < cfg.gain_threshold) {
            reject(c, RejectReason::kLowGain);
            return;
          }
        }
        if (now_s - c.phase_start_s > cfg.active_merge_timeout_s) {
          reject(c, RejectReason::kTimeout);
          return;
        }
        // Keep the look-ahead path fresh: drop passed waypoints, re-plan from here when it runs out.
        advance_path(c, *pos);
        if (c.path.empty()) {
          const double remaining = cfg.strategy == MergeStrategy::kTrust
                                       ? std::max(0.0, cfg.trust_repeat_distance_m - c.active_travelled_m)
                                       : eq2_distance(w);
          c.planned_distance_m = remaining;
          c.path = lookahead_path(c, *pos, remaining);
          c.front_since_s = now_s;
        }
        if (!c.path.empty()) {
          c.idle_since_s = -1;
        } else if (c.idle_since_s < 0) {
          c.idle_since_s = now_s;
        } else if (cfg.strategy == MergeStrategy::kMuiTare && now_s - c.idle_since_s >= cfg.verification_handover_after_s) {
          hand_over(c);
        }
        return;
      }
      case CandidateState::kMerged:
      case CandidateState::kRejected: return;
    }
  }

  // The look-ahead path as the agent follows it. The server sends the path from the waypoint nearest to
  // the agent onward (server/app), and the greedy tour can pass near the agent again later: waypoints
  // before the nearest one are dropped here too, so the engine waits for the waypoint the agent is
  // actually driving to (a HIL verifier circled for 50 s between a later waypoint and the one the engine
  // waited for). Those skipped key poses stay unvisited and come back when the path is re-planned. A first
  // waypoint not reached within verify_waypoint_timeout_s (behind a wall for the straight-line follower,
  // or a place the agent cannot get to) is given up: marked visited, not waited for.
  void advance_path(Candidate& c, const Eigen::Vector3d& pos) {
    const size_t before = c.path.size();
    size_t nearest = 0;
    double best = std::numeric_limits<double>::infinity();
    for (size_t i = 0; i < c.path.size(); ++i) {
      const double d = (c.path[i] - pos).norm();
      if (d < best) {
        best = d;
        nearest = i;
      }
    }
    c.path.erase(c.path.begin(), c.path.begin() + static_cast<long>(nearest));
    while (!c.path.empty() && (c.path.front() - pos).norm() <= cfg.overlap_reached_radius_m) c.path.erase(c.path.begin());
    if (c.path.size() != before) {
      c.front_since_s = now_s;
    } else if (!c.path.empty() && now_s - c.front_since_s > cfg.verify_waypoint_timeout_s) {
      mark_visited(c, c.path.front());
      c.path.erase(c.path.begin());
      c.front_since_s = now_s;
    }
  }

  // Alg. 2 sends the agent nearer the overlap; when the other agent has no key poses left for it to
  // repeat (all passed, the other standing still), holding position cannot add evidence and eq. 3 only
  // decays (a true HIL candidate held 52 s at w 0.75 and was rejected on low gain). The other agent, when
  // free, verifies instead: back to the overlap along its own trajectory, then along this agent's key
  // poses, eq. 3 still measured from the first active merge's start (t0, w0). Once per candidate.
  void hand_over(Candidate& c) {
    if (c.handed_over) return;
    const SegmentId other = c.verifier_segment == c.a ? c.b : c.a;
    const auto cur = store.current_segment(other.agent);
    const auto pos = position_of(other.agent);
    if (!cur || !(*cur == other) || !pos || busy(other.agent)) return;
    release(c);
    c.handed_over = true;
    c.verifier = other.agent;
    c.verifier_segment = other;
    c.visited_other.clear();  // indices of the new other side (the previous verifier's keyframes)
    c.idle_since_s = -1;
    c.state = CandidateState::kBackToOverlap;
    c.phase_start_s = now_s;
    c.path = back_path(c, other, *pos);
    c.planned_distance_m = path_length(*pos, c.path);
    emit(MergeEvent::Kind::kVerificationStarted, c, other.agent);
  }

  void start_verification(Candidate& c) {
    // Alg. 1: choose the agent whose distance to the overlap is shorter (along its own trajectory).
    AgentId best_agent = 0;
    SegmentId best_side;
    double best_d = std::numeric_limits<double>::infinity();
    for (const SegmentId side : {c.a, c.b}) {
      const auto cur = store.current_segment(side.agent);
      const auto pos = position_of(side.agent);
      if (!cur || !(*cur == side) || !pos || busy(side.agent)) continue;
      const auto path = back_path(c, side, *pos);
      const double d = path_length(*pos, path);
      if (d < best_d) {
        best_d = d;
        best_agent = side.agent;
        best_side = side;
      }
    }
    if (best_agent == 0) return;  // nobody free: stay detected, try again next update
    c.verifier = best_agent;
    c.verifier_segment = best_side;
    c.state = CandidateState::kBackToOverlap;
    c.phase_start_s = now_s;
    c.verify_start_s = now_s;
    c.path = back_path(c, best_side, *position_of(best_agent));
    c.planned_distance_m = best_d;
    emit(MergeEvent::Kind::kVerificationStarted, c, best_agent);
  }

  void release(Candidate& c) {
    if (c.verifier == 0) return;
    const AgentId agent = c.verifier;
    c.verifier = 0;
    c.path.clear();
    emit(MergeEvent::Kind::kAgentReleased, c, agent);
  }

  void back_to_detected(Candidate& c) {
    release(c);
    c.state = CandidateState::kDetected;
  }

  void finish_merge(Candidate& c, bool refine) {
    if (refine) {
      Candidate trial = c;
      if (refine_transform(trial, /*final=*/true)) {
        c.T_Aa_Ab = trial.T_Aa_Ab;
        c.icp = trial.icp;
      }
      // A transform the final ICP cannot pin down horizontally is as good as a shifted copy of itself.
      if (cfg.strategy == MergeStrategy::kMuiTare &&
          horizontal_observability(c.icp.information) < cfg.min_horizontal_observability) {
        reject(c, RejectReason::kUnobservable);
        return;
      }
    }
    const bool redundant = graph.same_submap(c.a, c.b);
    c.T_at_merge = c.T_Aa_Ab;
    if (cfg.refinement.enabled) {
      for (size_t k = 0; k < store.segment(c.b)->keyframes.size(); ++k) add_colocated(c, c.b, k);
    }
    // What the merge's ICP aligned: the descriptor pairs. The co-located keyframes already there count as
    // growth, so the first refinement can run at the next update.
    c.refined_L = c.L();
    graph.add_edge(GraphEdge{c.a, c.b, c.T_Aa_Ab});
    merged_pairs.insert({std::min(c.a, c.b), std::max(c.a, c.b)});
    c.state = CandidateState::kMerged;
    ++stats.merges;
    emit(MergeEvent::Kind::kMerged, c, c.verifier);
    release(c);
    if (!redundant) rebuild_submaps();
  }

  // The keyframe of `other` nearest to p (in other's frame) within the co-location radius, if any.
  std::optional<size_t> colocated_partner(SegmentId other, const Eigen::Vector3d& p) const {
    const Segment& os = *store.segment(other);
    const size_t j = nearest_keyframe(os, p);
    if (j >= os.keyframes.size() || (os.keyframes[j].position_A() - p).norm() > cfg.refinement.colocated_radius_m) return std::nullopt;
    return j;
  }
  // Keyframe i of segment s, placed by the merged T: a new co-located pair when it lands near the other side.
  void add_colocated(Candidate& c, SegmentId s, size_t i) {
    if (s == c.b) {
      if (c.colocated_b.count(i)) return;
      if (const auto j = colocated_partner(c.a, c.T_Aa_Ab * kf(s, i).position_A())) {
        c.colocated.emplace_back(*j, i);
        c.colocated_b.insert(i);
      }
    } else if (s == c.a) {
      const auto k = colocated_partner(c.b, c.T_Aa_Ab.inverse() * kf(s, i).position_A());
      if (k && !c.colocated_b.count(*k)) {
        c.colocated.emplace_back(i, *k);
        c.colocated_b.insert(*k);
      }
    }
  }

  // Re-aligns merged connections over their accumulated overlap (overlap_refinement.hpp) once it has
  // grown enough since the last alignment; an accepted correction moves the edge, so the sub-maps follow.
  void refine_merged() {
    if (!cfg.refinement.enabled) return;
    bool moved = false;
    for (auto& c : candidates) {
      if (c.state != CandidateState::kMerged) continue;
      const int n = c.overlap_size();
      if (n - c.refined_L < cfg.refinement.min_new_pairs || n < cfg.refinement.growth_ratio * c.refined_L) continue;
      c.refined_L = n;
      std::vector<OverlapPairInput> in;
      for (const auto& p : c.pairs) {
        const auto& ka = kf(c.a, p.query_index);
        const auto& kb = kf(c.b, p.target_index);
        in.push_back(OverlapPairInput{&ka.T_A_S, &ka.points_S, &kb.T_A_S, &kb.points_S,
                                      pair_transform(ka.T_A_S, kb.T_A_S, p.yaw_rad).inverse()});
      }
      for (const auto& [ia, ib] : c.colocated) {
        const auto& ka = kf(c.a, ia);
        const auto& kb = kf(c.b, ib);
        // Paired by where T puts them, so they agree with T by construction: the ICP judges them.
        in.push_back(OverlapPairInput{&ka.T_A_S, &ka.points_S, &kb.T_A_S, &kb.points_S, c.T_Aa_Ab});
      }
      // One gate for the merge and its refinements.
      const RefinementGates gates{cfg.icp_min_inlier_ratio, cfg.min_horizontal_observability, cfg.icp_max_point_range_m};
      const RefinementResult r = refine_overlap(c.T_Aa_Ab, in, cfg.refinement, gates, merge_icp_stages(), cfg.icp);
      ++c.refinement_attempts;
      ++stats.refinement_attempts;
      c.last_refinement = r.verdict;
      c.last_refinement_change_m = r.change_m;
      c.last_refinement_change_deg = r.change_rad * 180.0 / std::numbers::pi;
      if (!r.accepted()) continue;
      c.T_Aa_Ab = r.T_Aa_Ab;
      c.icp = r.icp;
      ++c.refinements;
      ++stats.refinements;
      graph.update_edge(c.a, c.b, c.T_Aa_Ab);
      moved = true;
      emit(MergeEvent::Kind::kRefined, c);
    }
    if (moved) rebuild_submaps();
  }

  void reject(Candidate& c, RejectReason reason) {
    c.state = CandidateState::kRejected;
    c.reason = reason;
    if (verified_rejection(reason)) remember_rejection(c);
    ++stats.rejections;
    emit(MergeEvent::Kind::kRejected, c, c.verifier);
    release(c);
  }

  void remember_rejection(const Candidate& c) {
    for (auto& r : rejected) {
      const bool same = (r.a == c.a && r.b == c.b);
      const bool swapped = (r.a == c.b && r.b == c.a);
      if (!same && !swapped) continue;
      const Eigen::Isometry3d T = same ? r.T_Aa_Ab : r.T_Aa_Ab.inverse();
      if (!transforms_close(T, c.T_Aa_Ab, cfg.rejected_match_translation_m, cfg.rejected_match_rotation_rad)) continue;
      ++r.strikes;
      r.L = std::max(r.L, c.L());
      r.until_s = now_s + cfg.rejection_memory_s * std::ldexp(1.0, std::min(r.strikes - 1, 20));
      return;
    }
    rejected.push_back(RejectedConnection{c.a, c.b, c.T_Aa_Ab, c.L(), 1, now_s + cfg.rejection_memory_s});
  }

  void rebuild_submaps() {
    submaps.clear();
    for (const auto& g : graph.submaps()) {
      SubMap m;
      m.anchor = g.anchor;
      m.id = (static_cast<uint32_t>(g.anchor.agent) << 24) | (g.anchor.session & 0xffffffu);
      for (const auto& [seg, T] : g.T_M_A) m.members.push_back(SubMapMember{seg, T});
      submaps.push_back(std::move(m));
    }
  }

  void rebuild_requests() {
    requests.clear();
    for (const auto& c : candidates) {
      if (!c.live() || c.verifier == 0) continue;
      if (c.state != CandidateState::kBackToOverlap && c.state != CandidateState::kActiveMerge) continue;
      VerificationRequest r;
      r.candidate = c.id;
      r.agent = c.verifier;
      r.session = c.verifier_segment.session;
      r.phase = c.state == CandidateState::kBackToOverlap ? VerificationPhase::kBackToOverlap : VerificationPhase::kActiveMerge;
      r.waypoints_A = c.path;
      r.planned_distance_m = c.planned_distance_m;
      requests.push_back(std::move(r));
    }
  }
};

MergeEngine::MergeEngine(MergeConfig config) : impl_(std::make_unique<Impl>(std::move(config))) {}
MergeEngine::~MergeEngine() = default;

KeyframeVerdict MergeEngine::add_keyframe(const Keyframe& kf) { return impl_->add_keyframe(kf); }
void MergeEngine::update(double now_s, const std::vector<AgentPose>& poses) { impl_->update(now_s, poses); }
const std::vector<SubMap>& MergeEngine::submaps() const { return impl_->submaps; }

std::optional<std::pair<const SubMap*, Eigen::Isometry3d>> MergeEngine::submap_of(AgentId agent) const {
  const auto seg = impl_->store.current_segment(agent);
  if (!seg) return std::nullopt;
  for (const auto& m : impl_->submaps) {
    for (const auto& member : m.members) {
      if (member.segment == *seg) return std::make_pair(&m, member.T_M_A);
    }
  }
  return std::nullopt;
}

const std::vector<VerificationRequest>& MergeEngine::verification_requests() const { return impl_->requests; }

std::vector<MergeEvent> MergeEngine::take_events() {
  std::vector<MergeEvent> out;
  out.swap(impl_->events);
  return out;
}

std::vector<CandidateView> MergeEngine::candidates() const {
  std::vector<CandidateView> out;
  for (const auto& c : impl_->candidates) {
    CandidateView v;
    v.id = c.id;
    v.a = c.a;
    v.b = c.b;
    v.state = c.state;
    v.reason = c.reason;
    v.overlap_length = c.L();
    v.descriptor_sq_sum = c.sq_sum;
    v.w = impl_->w_of(c);
    v.gain = c.gain;
    v.T_Aa_Ab = c.T_Aa_Ab;
    v.verifying_agent = c.verifier;
    v.verify_distance_m = c.travelled_m;
    v.verify_time_s = c.verify_time_s;
    v.distinctive_pairs = c.distinctive;
    v.contradictions = c.contradictions;
    v.history_agree = c.history_agree;
    v.history_disagree = c.history_disagree;
    v.icp_converged = c.icp.converged;
    v.icp_inlier_ratio = c.icp.inlier_ratio;
    v.icp_fitness = c.icp.fitness;
    v.free_space_observed = c.free_space.observed;
    v.free_space_violations = c.free_space.violations;
    v.icp_horizontal_observability = horizontal_observability(c.icp.information);
    v.tilt_deg = tilt_rad(c.T_Aa_Ab) * 180.0 / std::numbers::pi;
    v.pair_height_spread_m = height_spread_m(impl_->pair_transforms(c));
    v.refinements = c.refinements;
    v.refinement_attempts = c.refinement_attempts;
    v.last_refinement = c.last_refinement;
    v.last_refinement_change_m = c.last_refinement_change_m;
    v.last_refinement_change_deg = c.last_refinement_change_deg;
    v.colocated_pairs = static_cast<int>(c.colocated.size());
    v.ambiguity_checks = c.ambiguity_checks;
    v.ambiguous = c.ambiguity.ambiguous;
    v.ambiguity_own_share = c.ambiguity.judged ? c.ambiguity.own.violation_share() : -1.0;
    v.ambiguity_best_competitor_share = c.ambiguity.judged ? c.ambiguity.best_competitor_share : -1.0;
    for (const auto& comp : c.ambiguity.competitors) {
      const auto e = cycle_error(comp.T_Aa_Ab, c.T_Aa_Ab);
      v.ambiguity_competitors.push_back(CandidateView::Competitor{
          comp.kind == AmbiguityCompetitor::Kind::kPlace, comp.votes, comp.turn_deg, comp.fits, comp.inlier_ratio,
          comp.free_space.observed > 0 ? comp.free_space.violation_share() : -1.0, e.translation_m, e.rotation_rad * 180.0 / std::numbers::pi,
          comp.T_Aa_Ab});
    }
    v.T_Aa_Ab_at_merge = c.state == CandidateState::kMerged ? c.T_at_merge : c.T_Aa_Ab;
    for (const auto& p : c.pairs) {
      v.pairs.push_back(CandidatePairView{p.query_index, p.target_index, impl_->kf(c.a, p.query_index).position_A(),
                                          impl_->kf(c.b, p.target_index).position_A(), p.distance, p.alternative_distance});
    }
    out.push_back(v);
  }
  return out;
}

const MergeStats& MergeEngine::stats() const { return impl_->stats; }
const MergeConfig& MergeEngine::config() const { return impl_->cfg; }

}  // namespace muitare::server::merge

