// Every tunable of sub-map merging in one value, each default with its meaning in the MUI-TARE paper
// (Section "Adaptive Map Merging", eq. 1-3, Algorithms 1-2). Units: metres, seconds, radians.
#pragma once

#include <cstdint>

#include "server/merge/contradiction_sprt.hpp"
#include "server/merge/free_space_check.hpp"
#include "server/merge/overlap_refinement.hpp"
#include "server/merge/scan_context.hpp"
#include "server/merge/transform_ambiguity.hpp"
#include "server/registration/icp.hpp"

namespace muitare::server::merge {

// How a detected overlap becomes a merge. All three run behind the same MergeEngine interface.
enum class MergeStrategy : uint8_t {
  kMuiTare,  // adaptive (paper Alg. 1-2): merge at once when w >= threshold, else verify actively
  kSmmr,     // aggressive baseline (SMMR-style): merge as soon as an overlap is detected and ICP converges
  kTrust,    // conservative baseline (TRUST-Explorer-style): always repeat trust_repeat_distance_m of the
             // other agent's trajectory, then merge if the repetition confirmed the overlap
};

const char* to_string(MergeStrategy s);
bool parse_strategy(const char* name, MergeStrategy* out);  // "mui-tare", "smmr", "trust"

struct MergeConfig {
  MergeStrategy strategy = MergeStrategy::kMuiTare;

  // --- Inner connection, eq. 1: w = exp(-(||F_i - F_j||^2 + C_w) / (2 L^2 + eps)).
  // ||F_i - F_j||^2 is the squared norm of the stacked descriptor differences over the overlap, i.e. the
  // sum over matched keyframe pairs of the squared Scan Context distance (each in [0, 1]); L is the
  // number of matched keyframe pairs. With these defaults a clean overlap (distance ~0.2 per pair) gives
  // w = 0.33 at L = 3 and reaches w_thresh = 0.8 at L = 7.
  double C_w = 20.0;    // prior cost of an overlap: the shorter the sequence, the less it is trusted
  double eps = 1e-6;    // keeps eq. 1 finite at L = 0
  double merge_threshold = 0.8;  // w_thresh: segments with w >= this are clustered into one sub-map

  // --- Travel estimate, eq. 2: dist = C_w (1/ln w_t - 1/ln w_thresh), in metres along the other
  // agent's transformed key poses; clamped to [min, max] because eq. 2 is unbounded near w = 1 and w = 0.
  double min_verify_distance_m = 5.0;
  double max_verify_distance_m = 60.0;

  // --- Verification gain, eq. 3: G = (w_t - w_t0 + C_eps) / (|t - t0| + eps_gain).
  // A false overlap adds no consistent matches, so G decays like C_eps / dt and is rejected after about
  // C_eps / gain_threshold seconds of active merge without progress (here 30 s).
  double C_eps = 0.3;
  double gain_eps = 1.0;           // seconds; bounds G right after t0
  double gain_threshold = 0.01;    // 1/s: below this the connection is removed from the graph G

  // --- Place recognition (AutoMerge's data association, here Scan Context).
  ScanContextConfig descriptor;
  int retrieval_candidates = 5;        // ring-key nearest neighbours per other segment, re-ranked by full SC
  double match_distance = 0.30;        // SC distance below which two keyframes are a match
  int min_sequence_length = 3;         // L at which a matched sequence becomes a candidate connection
  int max_sequence_gap = 2;            // keyframes a sequence may skip on either side and stay consecutive
  // IsMatchValid: the per-pair relative transforms of a sequence must agree.
  double sequence_translation_tolerance_m = 2.0;
  double sequence_yaw_tolerance_rad = 0.20;
  // ... and on height (z of the transform): the odometry's z is good to centimetres (IMU attitude), and
  // Scan Context cannot tell floors apart; 0.5 m leaves room for a few degrees of heading error on a ramp.
  double sequence_height_tolerance_m = 0.5;
  // Extension of a live candidate: a new keyframe predicted (through T) within this radius of a keyframe
  // of the other segment, and matching it, adds one pair to the overlap.
  double extension_radius_m = 3.0;

  // --- Uniqueness of a match (mui-tare only; the baselines take every match at face value). In an
  // aliased world (identical floors, a featureless corridor, symmetric surroundings) a keyframe looks like
  // several places of the other segment; such a match says nothing about *which* place it is. A pair is
  // distinctive when every keyframe of the other segment farther than ambiguity_radius_m from the matched
  // one is at least ambiguity_margin worse (a ratio test in the spirit of Lowe's). mui-tare merges only
  // when, besides w >= merge_threshold, at least min_distinctive_pairs of the overlap are distinctive.
  double ambiguity_radius_m = 10.0;
  double ambiguity_margin = 0.05;
  int ambiguity_candidates = 20;     // ring-key neighbours searched for the alternative
  int min_distinctive_pairs = 3;
  // The overlap must also be this large in space on both sides (bounding-box diagonal of its keyframes):
  // L counts keyframe pairs, and an agent turning on the spot makes several keyframes of one place (the
  // garage's half-turn-symmetric corners matched at L = 7 within 3 m).
  double min_overlap_extent_m = 8.0;
  // Negative evidence (mui-tare only): a keyframe that T predicts within contradiction_radius_m of a
  // keyframe of the other segment but whose descriptor does not match contradicts T. The candidate is
  // rejected once it has min_contradictions and they outnumber the pairs found since detection by more
  // than max_contradiction_share (of both). A true overlap contradicts rarely (3 against 26 new pairs in
  // the synthetic overlap test); the planted aliased rooms 23 against 1.
  // 1.0 m (was 1.5): the descriptor itself stops matching a true co-located keyframe beyond about 1 m
  // (20 rings over 30 m: a ring is 1.5 m wide). Measured on truth-co-located keyframe pairs of HIL and
  // in-process campus-patch logs (session 5): Scan Context distance >= 0.5 in 6 of 425 pairs less than
  // 1 m apart, in 40 of 99 pairs 1.0-1.5 m apart. At 1.5 m a true T's history (a few tenths of a metre
  // off at the overlap, more farther away) was "contradicted" in 5 of 8 HIL runs.
  double contradiction_radius_m = 1.0;
  // ... and whose descriptor distance is at least this (a clear mismatch; between match_distance and this
  // a keyframe is neither a pair nor a contradiction).
  double contradiction_distance = 0.50;
  int min_contradictions = 4;
  double max_contradiction_share = 0.5;
  // At the merge decision (mui-tare) the same test runs over everything both segments have seen, outside
  // the overlap, with a stricter share: a true overlap has few such co-located keyframes and they rarely
  // disagree (0 of 2, 3 of 4 in the runs measured); a garage alias between a floor's edge and the deck
  // agreed 36 times and disagreed 12 (25 %).
  double max_history_contradiction_share = 0.2;
  // Both rules (live and history) also need the counts to be evidence (contradiction_sprt.hpp): the
  // sequential test of disagreements against agreements (live: the pairs found since detection; history:
  // the co-located keyframes that matched) at p_true 0.25, p_alias 0.75, alpha 0.01, i.e. disagreements
  // must outnumber agreements by 5 (ln 100 / ln 3 = 4.2). Session 6: 4 / 4 history and 4 live against
  // 0 new pairs had rejected true HIL candidates (docs/merge.md, "Session 6"); the planted aliased rooms
  // (23 against 1) are far beyond it.
  ContradictionTest contradiction_test;
  // The history rule's test is less forgiving (alpha 0.05: disagreements must outnumber agreements by 3,
  // ln 20 / ln 3 = 2.7). Session 7: a VM run merged an 8.6 deg alias on history 1 agree / 5 disagree that
  // alpha 0.01 let through; the live rule keeps 0.01 because a true HIL candidate had 4 live contradictions
  // against 0 new pairs. Replays at 0.05 for the history rule: 16 garage logs the same decisions, 72 HIL
  // logs the same merges except one true 0.66 m merge (0 wrong either way).
  ContradictionTest history_contradiction_test{0.25, 0.75, 0.05};
  // Free-space consistency (mui-tare, free_space_check.hpp): both segments' scans overlaid through T; a
  // transform whose overlaid points fall into space the other agent saw empty in more than this share
  // (measured: true overlaps 2-5 % in the garage and on campus-patch, 10 % for a rebooted agent in the
  // loop corridor; garage aliases 17-92 %)
  // (of at least min_free_space_observed points that fell where the other one looked) is rejected as
  // contradicted, at detection and again at the merge decision.
  FreeSpaceConfig free_space;
  double max_free_space_violation_share = 0.15;
  // Degeneracy (mui-tare, at the merge): the final ICP's horizontal observability (transform_checks.hpp,
  // smallest over largest eigenvalue of the xy information) must reach this, or the transform is not
  // determined along one horizontal direction (a pillar grid, a strip between walls: the ICP aligns a
  // shifted or turned copy as well) and the candidate is rejected (`unobservable`). Measured (session 5):
  // 44 true candidates of 14 HIL logs and the half garage 0.43-0.96; a garage quarter-turn alias that
  // merged (log g2s2, 89 m / 91 deg) 0.18, the strip alias 0.08.
  double min_horizontal_observability = 0.3;
  int min_free_space_observed = 200;
  // Ambiguity (mui-tare, at the merge decision; transform_ambiguity.hpp): T, re-aligned, must fit the data
  // clearly better than T turned by a quarter, half and three quarters of a turn about the overlap and
  // re-aligned, and than the other places the overlap's keyframes look like (session 10: the room next
  // door, not turned), each re-aligned.
  // An ambiguous overlap is not merged; it stays in (or goes to) active verification, whose path leads
  // beyond the ambiguous place, and is judged again as the overlap grows (every
  // ambiguity_rejudge_new_pairs new pairs). gate = false: judged and reported, never held.
  AmbiguityConfig turn_ambiguity;
  bool turn_ambiguity_gate = true;
  int ambiguity_rejudge_new_pairs = 2;

  // --- Transform (ICP between the associated clouds, started from the descriptor yaw).
  registration::IcpConfig icp;
  // Below this the transform estimate is not trusted (candidate rejected). Sparse 16-line scans of a true
  // garage overlap reach only 0.3-0.4; 0.3 merged the half-size garage's true overlaps earlier (61 s against
  // 71 s) with no wrong merge on 15 logs, but broke RunFaults.ARebootedAgentRejoinsAndIsMergedAgain (the
  // rebooted agent was not merged again within 30 s), so it stays 0.5 until that is understood.
  double icp_min_inlier_ratio = 0.5;
  int icp_max_keyframes = 8;           // keyframes of each side accumulated into the ICP clouds
  double icp_voxel_m = 0.3;            // downsampling of the accumulated clouds before ICP
  // The refinement at the merge (precision of the merged transform): more keyframes of the overlap and a
  // last stage at a finer voxel (0 = none) with half the correspondence distance.
  // 16 (8 before session 7): the overlap's first 8 pairs left later pairs out of the final alignment;
  // replayed on 72 HIL logs (89 merges, the same decisions) the rotation error at the overlap fell from a
  // median 0.90 to 0.76 degrees (within 1 degree: 50 -> 54 merges), translation unchanged (median
  // 0.13 m); 32 or 64 gave the same (overlaps at the merge are at most about 16 pairs).
  int merge_icp_max_keyframes = 16;
  double merge_icp_final_voxel_m = 0.15;
  // Points farther than this from their own sensor are left out of the ICP clouds: far returns are sparse
  // and mostly seen from one side only, so they only lower the inlier ratio of a true overlap (the
  // simulated lidar reaches 100 m; the descriptor itself stops at 30 m).
  double icp_max_point_range_m = 25.0;

  // --- Active verification (Alg. 2).
  double overlap_reached_radius_m = 2.0;   // BackToOverlap ends when the agent is this close to the overlap
  double waypoint_spacing_m = 1.0;         // spacing of the waypoints handed to the planner
  double trajectory_link_radius_m = 1.5;   // own-trajectory graph: keyframes this close are linked (A*)
  double back_to_overlap_timeout_s = 600;  // an agent that cannot get back is released, candidate rejected
  double active_merge_timeout_s = 600;     // hard bound on one active merge
  // A look-ahead waypoint the verifier has not reached after this long is given up (marked passed): the
  // agent's follower drives straight at it and may never get there (a wall between, a slope).
  double verify_waypoint_timeout_s = 30;
  // An active merge with nothing left to repeat of the other agent's key poses for this long hands the
  // verification to the other agent (when it is free), once per candidate (merge_engine.cpp, hand_over).
  double verification_handover_after_s = 5;

  // --- Baseline trust: length of the other agent's trajectory always repeated before merging.
  double trust_repeat_distance_m = 30.0;
  double trust_confirm_ratio = 0.5;  // share of the repeated key poses that must match again to merge

  // --- Memory of rejected connections (re-detection). A rejection for lack of evidence (icp-failed,
  // timeout, segment-ended) suppresses nothing: the next matched sequence of the same connection is a new
  // candidate, and it takes over the rejected candidate's pairs (the earlier evidence is kept, not lost).
  // A verified rejection (low-gain, contradicted, not-confirmed, inconsistent-cycle) suppresses the
  // re-detection of the same connection (same segments, transform within the tolerances below) for
  // rejection_memory_s, doubled at each further verified rejection of it; a suppressed sequence keeps
  // growing and overrides the memory once it is rejection_override_length pairs long and at least twice
  // as long as the overlap that was rejected (much stronger evidence than before).
  double rejection_memory_s = 120.0;
  double rejected_match_translation_m = 3.0;
  double rejected_match_rotation_rad = 0.3;
  int rejection_override_length = 10;

  // --- Refinement after the merge (overlap_refinement.hpp): merged connections keep collecting pairs and
  // are re-aligned over the accumulated overlap. Its quality gates are the merge's own (RefinementGates from
  // icp_min_inlier_ratio, min_horizontal_observability and icp_max_point_range_m above).
  OverlapRefinementConfig refinement;

  // --- Sub-map consistency: a merged edge that closes a cycle must agree with the sub-map's transforms.
  double cycle_translation_tolerance_m = 0.5;
  double cycle_rotation_tolerance_rad = 0.035;  // 2 degrees
};

}  // namespace muitare::server::merge
