// muitare-merge LOG [--strategy mui-tare|smmr|trust] [--truth FILE]
// Replays a candump log of keyframe traffic through the merge engine offline and prints one JSON object:
// the sub-maps formed (members and T_M_A, 4x4 row-major), the merge events, every candidate connection
// and the counters. With --truth (the ground-truth file of `muitare-sim hil`, or `muitare-merge-truth`'s
// output for a simulation run) every merge is also judged: `merge_errors` (trans_err_m, rot_err_deg,
// wrong at the reports' thresholds; judged at the overlap when the truth has trajectories, else against
// the start poses: `judged` says which; the start judgement also as trans_err_start_m, rot_err_start_deg)
// and `wrong_merges`.
// Exit status: 0 done, 2 usage, unreadable log or unreadable truth.
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>

#include "server/report/merge_error.hpp"
#include "tools/merge-replay/truth.hpp"

#include "tools/merge-replay/replay.hpp"

namespace {

// Writes a judgement's keys (trans_err_m, rot_err_deg and, with_wrong, wrong: the primary judgement;
// trans_err_start_m, rot_err_start_deg; judged; overlap_pairs); returns whether it is wrong.
bool add_judgement(nlohmann::json& j, const muitare::server::MergeJudgement& judgement, bool with_wrong) {
  const auto* e = judgement.primary();
  if (e == nullptr) return false;
  j["trans_err_m"] = e->trans_err_m;
  j["rot_err_deg"] = e->rot_err_deg;
  if (with_wrong) j["wrong"] = e->wrong;
  if (judgement.start) {
    j["trans_err_start_m"] = judgement.start->trans_err_m;
    j["rot_err_start_deg"] = judgement.start->rot_err_deg;
  }
  j["judged"] = judgement.judged();
  if (judgement.overlap) j["overlap_pairs"] = judgement.overlap->pairs;
  return e->wrong;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace muitare;
  using namespace muitare::server::merge;
  std::string path, truth_path;
  bool dump_pairs = false;
  MergeConfig cfg;
  const char* usage = "usage: muitare-merge LOG [--strategy mui-tare|smmr|trust] [--truth FILE [--pairs]] [--set NAME=VALUE]...\n";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--strategy" && i + 1 < argc) {
      if (!parse_strategy(argv[++i], &cfg.strategy)) {
        std::fprintf(stderr, "muitare-merge: unknown strategy '%s' (mui-tare, smmr, trust)\n", argv[i]);
        return 2;
      }
    } else if (a == "--set" && i + 1 < argc) {
      // Offline tuning: --set NAME=VALUE for a numeric MergeConfig field (the names below).
      const std::string kv = argv[++i];
      const auto eq = kv.find('=');
      double* field = nullptr;
      int* ifield = nullptr;
      const std::string name = kv.substr(0, eq);
      if (name == "icp_min_inlier_ratio") field = &cfg.icp_min_inlier_ratio;
      if (name == "match_distance") field = &cfg.match_distance;
      if (name == "merge_threshold") field = &cfg.merge_threshold;
      if (name == "ambiguity_margin") field = &cfg.ambiguity_margin;
      if (name == "contradiction_radius_m") field = &cfg.contradiction_radius_m;
      if (name == "contradiction_distance") field = &cfg.contradiction_distance;
      if (name == "rejection_memory_s") field = &cfg.rejection_memory_s;
      if (name == "min_overlap_extent_m") field = &cfg.min_overlap_extent_m;
      if (name == "max_history_contradiction_share") field = &cfg.max_history_contradiction_share;
      if (name == "contradiction_p_true") field = &cfg.contradiction_test.p_true;
      if (name == "contradiction_p_alias") field = &cfg.contradiction_test.p_alias;
      if (name == "contradiction_alpha") field = &cfg.contradiction_test.alpha;
      if (name == "history_contradiction_alpha") field = &cfg.history_contradiction_test.alpha;
      if (name == "merge_icp_final_voxel_m") field = &cfg.merge_icp_final_voxel_m;
      if (name == "max_free_space_violation_share") field = &cfg.max_free_space_violation_share;
      if (name == "min_horizontal_observability") field = &cfg.min_horizontal_observability;
      if (name == "sequence_height_tolerance_m") field = &cfg.sequence_height_tolerance_m;
      if (name == "verify_waypoint_timeout_s") field = &cfg.verify_waypoint_timeout_s;
      if (name == "verification_handover_after_s") field = &cfg.verification_handover_after_s;
      double ambiguity_mode = -1;
      if (name == "turn_ambiguity") field = &ambiguity_mode;  // 0 off, 1 gate, 2 judged and reported only
      if (name == "ambiguity_min_ratio") field = &cfg.turn_ambiguity.min_ratio;
      if (name == "ambiguity_min_margin") field = &cfg.turn_ambiguity.min_margin;
      if (name == "ambiguity_min_inlier_ratio") field = &cfg.turn_ambiguity.min_inlier_ratio;
      if (name == "ambiguity_rejudge_new_pairs") ifield = &cfg.ambiguity_rejudge_new_pairs;
      if (name == "ambiguity_max_place_competitors") ifield = &cfg.turn_ambiguity.max_place_competitors;
      double realign_own = -1;
      if (name == "ambiguity_realign_own") field = &realign_own;  // 0 or 1
      if (name == "ambiguity_place_max_distance") field = &cfg.turn_ambiguity.place_max_distance;
      if (name == "ambiguity_place_colocated_radius_m") field = &cfg.turn_ambiguity.place_colocated_radius_m;
      double refine_enabled = -1;
      if (name == "refine_after_merge") field = &refine_enabled;  // 0 or 1
      if (name == "refine_growth_ratio") field = &cfg.refinement.growth_ratio;
      if (name == "refine_colocated_radius_m") field = &cfg.refinement.colocated_radius_m;
      if (name == "refine_max_translation_m") field = &cfg.refinement.max_translation_m;
      if (name == "refine_max_rotation_rad") field = &cfg.refinement.max_rotation_rad;
      if (name == "refine_min_new_pairs") ifield = &cfg.refinement.min_new_pairs;
      if (name == "refine_max_keyframes") ifield = &cfg.refinement.max_keyframes;
      if (name == "merge_icp_max_keyframes") ifield = &cfg.merge_icp_max_keyframes;
      if (name == "icp_max_keyframes") ifield = &cfg.icp_max_keyframes;
      if (name == "min_contradictions") ifield = &cfg.min_contradictions;
      if (name == "min_distinctive_pairs") ifield = &cfg.min_distinctive_pairs;
      if (name == "min_sequence_length") ifield = &cfg.min_sequence_length;
      if (eq == std::string::npos || (field == nullptr && ifield == nullptr)) {
        std::fprintf(stderr, "muitare-merge: --set NAME=VALUE, unknown '%s'\n", kv.c_str());
        return 2;
      }
      const double v = std::strtod(kv.c_str() + eq + 1, nullptr);
      if (field != nullptr) *field = v;
      if (ifield != nullptr) *ifield = static_cast<int>(v);
      if (field == &refine_enabled) cfg.refinement.enabled = v != 0;
      if (field == &realign_own) cfg.turn_ambiguity.realign_own = v != 0;
      if (field == &ambiguity_mode) {
        cfg.turn_ambiguity.enabled = v != 0;
        cfg.turn_ambiguity_gate = v == 1;
      }
    } else if (a == "--pairs") {
      dump_pairs = true;  // with --truth: every connection's pairs with their true world positions
    } else if (a == "--truth" && i + 1 < argc) {
      truth_path = argv[++i];
    } else if (path.empty() && a.rfind("--", 0) != 0) {
      path = a;
    } else {
      std::fputs(usage, stderr);
      return 2;
    }
  }
  if (path.empty()) {
    std::fprintf(stderr, "usage: muitare-merge LOG [--strategy mui-tare|smmr|trust]\n");
    return 2;
  }
  std::optional<tools::ReplayTruth> truth;
  if (!truth_path.empty()) {
    std::ifstream tf(truth_path);
    std::stringstream text;
    text << tf.rdbuf();
    std::string why;
    if (!tf || !(truth = tools::parse_replay_truth(text.str(), &why))) {
      std::fprintf(stderr, "muitare-merge: cannot read the truth '%s': %s\n", truth_path.c_str(),
                   tf ? why.c_str() : "cannot open");
      return 2;
    }
  }
  std::ifstream in(path);
  if (!in) {
    std::fprintf(stderr, "muitare-merge: cannot open '%s'\n", path.c_str());
    return 2;
  }
  const auto r = tools::replay_log(in, cfg);
  nlohmann::json j;
  j["strategy"] = to_string(cfg.strategy);
  j["lines"] = r.lines;
  j["bad_lines"] = r.bad_lines;
  j["frames"] = r.frames;
  j["keyframes"] = r.keyframes;
  j["keyframes_partial"] = r.keyframes_partial;
  j["keyframes_accepted"] = r.stats.keyframes_accepted;
  j["candidates"] = r.stats.candidates;
  j["merges"] = r.stats.merges;
  j["rejections"] = r.stats.rejections;
  j["refinements"] = r.stats.refinements;
  j["refinement_attempts"] = r.stats.refinement_attempts;
  j["ambiguity_checks"] = r.stats.ambiguity_checks;
  j["ambiguity_holds"] = r.stats.ambiguity_holds;
  auto seg = [](const server::SegmentId& s) { return nlohmann::json{{"agent", s.agent}, {"session", s.session}}; };
  auto mat = [](const Eigen::Isometry3d& T) {
    std::vector<double> v;
    for (int i = 0; i < 16; ++i) v.push_back(T.matrix()(i / 4, i % 4));
    return v;
  };
  j["submaps"] = nlohmann::json::array();
  for (const auto& m : r.submaps) {
    nlohmann::json jm{{"id", m.id}, {"anchor", seg(m.anchor)}, {"members", nlohmann::json::array()}};
    for (const auto& mem : m.members) {
      nlohmann::json x = seg(mem.segment);
      x["T_M_A"] = mat(mem.T_M_A);
      jm["members"].push_back(x);
    }
    j["submaps"].push_back(jm);
  }
  j["events"] = nlohmann::json::array();
  for (const auto& e : r.events) {
    j["events"].push_back({{"kind", to_string(e.kind)}, {"time_s", e.time_s}, {"candidate", e.candidate},
                           {"a", seg(e.a)}, {"b", seg(e.b)}, {"w", e.w}, {"agent", e.agent},
                           {"reason", to_string(e.reason)}, {"T_Aa_Ab", mat(e.T_Aa_Ab)}});
  }
  j["connections"] = nlohmann::json::array();
  for (const auto& c : r.candidates) {
    j["connections"].push_back({{"candidate", c.id}, {"a", seg(c.a)}, {"b", seg(c.b)}, {"state", to_string(c.state)},
                                {"reason", to_string(c.reason)}, {"L", c.overlap_length}, {"w", c.w},
                                {"verify_distance_m", c.verify_distance_m}, {"verify_time_s", c.verify_time_s},
                                {"distinctive_pairs", c.distinctive_pairs}, {"contradictions", c.contradictions}, {"icp_converged", c.icp_converged}, {"icp_inlier_ratio", c.icp_inlier_ratio},
                                {"icp_fitness", c.icp_fitness}, {"icp_horizontal_observability", c.icp_horizontal_observability},
                                {"tilt_deg", c.tilt_deg}, {"fs_observed", c.free_space_observed}, {"fs_violations", c.free_space_violations}, {"history_agree", c.history_agree}, {"history_disagree", c.history_disagree}, {"pair_height_spread_m", c.pair_height_spread_m}, {"T_Aa_Ab", mat(c.T_Aa_Ab)},
                                {"refinements", c.refinements}, {"refinement_attempts", c.refinement_attempts},
                                {"last_refinement", c.refinement_attempts > 0 ? to_string(c.last_refinement) : "none"},
                                {"last_refinement_change_m", c.last_refinement_change_m},
                                {"last_refinement_change_deg", c.last_refinement_change_deg},
                                {"colocated_pairs", c.colocated_pairs}, {"T_Aa_Ab_at_merge", mat(c.T_Aa_Ab_at_merge)},
                                {"ambiguity_checks", c.ambiguity_checks}, {"ambiguous", c.ambiguous},
                                {"ambiguity_own_share", c.ambiguity_own_share},
                                {"ambiguity_best_competitor_share", c.ambiguity_best_competitor_share}});
    {
      auto& comps = j["connections"].back()["ambiguity_competitors"] = nlohmann::json::array();
      for (const auto& k : c.ambiguity_competitors) {
        comps.push_back({{"kind", k.place ? "place" : "turn"}, {"fits", k.fits}, {"inlier_ratio", k.inlier_ratio}, {"share", k.share},
                         {"offset_m", k.offset_m}, {"offset_deg", k.offset_deg}});
        if (k.place) {
          comps.back()["votes"] = k.votes;
        } else {
          comps.back()["turn_deg"] = k.turn_deg;
        }
        if (truth) {
          // Is the competitor the truth? (the same judge as the connection's own T)
          nlohmann::json tj;
          add_judgement(tj, tools::judge_replayed(r, *truth, c.a, c.b, k.T_Aa_Ab, 1e300), false);
          comps.back()["truth"] = tj;
        }
      }
    }
    if (truth) {
      // The latest estimate against every keyframe the replay had: judged at the overlap when the truth
      // has trajectories (trans_err_m, rot_err_deg), and at the start poses (the *_start keys).
      auto& jc = j["connections"].back();
      const auto judgement = tools::judge_replayed(r, *truth, c.a, c.b, c.T_Aa_Ab, 1e300);
      add_judgement(jc, judgement, false);
      if (c.state == CandidateState::kMerged) {
        // T as merged, before any refinement, judged against the same keyframes (the refinement's before).
        nlohmann::json at_merge;
        add_judgement(at_merge, tools::judge_replayed(r, *truth, c.a, c.b, c.T_Aa_Ab_at_merge, 1e300), false);
        jc["at_merge"] = at_merge;
      }
      const auto ta = truth->T_W_A.find(c.a.agent);
      const auto tb = truth->T_W_A.find(c.b.agent);
      if (ta != truth->T_W_A.end() && tb != truth->T_W_A.end()) {
        // Pairs whose two keyframes truly lie within 3 m of each other (3-D: another floor is not).
        int true_pairs = 0;
        nlohmann::json pj = nlohmann::json::array();
        for (const auto& p : c.pairs) {
          const Eigen::Vector3d wa = ta->second * p.p_a, wb = tb->second * p.p_b;
          const double gap = (wa - wb).norm();
          true_pairs += gap <= 3.0 ? 1 : 0;
          if (dump_pairs) {
            pj.push_back({{"ia", p.index_a}, {"ib", p.index_b}, {"d", p.distance}, {"alt", p.alternative_distance},
                          {"W_a", {wa.x(), wa.y(), wa.z()}}, {"W_b", {wb.x(), wb.y(), wb.z()}}, {"gap_m", gap}});
          }
        }
        jc["true_pairs"] = true_pairs;
        if (dump_pairs) jc["pairs"] = pj;
      }
    }
  }
  if (truth) {
    int wrong = 0;
    j["judged"] = truth->trajectories ? "overlap" : "start";
    j["merge_errors"] = nlohmann::json::array();
    for (const auto& e : r.events) {
      if (e.kind != MergeEvent::Kind::kMerged) continue;
      nlohmann::json m{{"time_s", e.time_s}, {"candidate", e.candidate}, {"agents", {e.a.agent, e.b.agent}}};
      // Keyframes that had arrived by the merge: what the merge aligned.
      const auto judgement = tools::judge_replayed(r, *truth, e.a, e.b, e.T_Aa_Ab, r.log_start_s + e.time_s);
      if (add_judgement(m, judgement, true)) ++wrong;
      j["merge_errors"].push_back(m);
    }
    j["wrong_merges"] = wrong;
  }
  std::printf("%s\n", j.dump().c_str());
  return 0;
}
