// Test support: closed-loop runs of the merge engine with scripted agents in a synthetic world. The test
// plays the lead's main loop and the planner: agents explore along their routes, and follow the engine's
// verification waypoints (converted from A_k to W with the ground truth only the test knows).
#pragma once

#include <functional>
#include <map>
#include <vector>

#include "server/merge/merge_engine.hpp"
#include "tests/server/merge/synthetic_world.hpp"

namespace muitare::test {

struct Scenario {
  World world;
  Lidar lidar;
  std::vector<ScriptedAgent> agents;
  double duration_s = 300;
  double dt_s = 0.5;
  // Optional: alters a keyframe before the engine sees it (sensor faults planted by a test).
  std::function<void(server::Keyframe&, double t_s)> alter_keyframe;
};

struct RunResult {
  std::vector<server::merge::MergeEvent> events;
  std::vector<server::merge::SubMap> submaps;
  std::vector<server::merge::CandidateView> candidates;
  server::merge::MergeStats stats;
  std::map<server::AgentId, Eigen::Isometry3d> T_W_A;  // ground truth per agent (current session)
  int wrong_merges = 0;                                 // merged edges off by > 1 m or > 5 degrees
  double worst_merge_translation_error_m = 0, worst_merge_rotation_error_deg = 0;
  bool any_request = false;
};

inline RunResult run(Scenario sc, const server::merge::MergeConfig& cfg, uint32_t seed = 1) {
  using namespace server::merge;
  MergeEngine engine(cfg);
  std::mt19937 rng(seed);
  RunResult out;
  for (auto& a : sc.agents) {
    a.pos_W = a.T_W_A.translation().head<2>();
    a.yaw_W = std::atan2(a.T_W_A.linear()(1, 0), a.T_W_A.linear()(0, 0));
  }
  std::map<server::AgentId, std::vector<Eigen::Vector2d>> wp_W;
  for (double t = 0; t <= sc.duration_s; t += sc.dt_s) {
    std::vector<AgentPose> poses;
    for (auto& a : sc.agents) {
      auto it = wp_W.find(a.id);
      a.step(sc.dt_s, it == wp_W.end() ? nullptr : &it->second);
      if (a.keyframe_due()) {
        server::Keyframe kf = a.make_keyframe(sc.world, sc.lidar, t, rng);
        if (sc.alter_keyframe) sc.alter_keyframe(kf, t);
        engine.add_keyframe(kf);
      }
      poses.push_back(AgentPose{a.id, a.T_A_B()});
    }
    engine.update(t, poses);
    wp_W.clear();
    for (const auto& r : engine.verification_requests()) {
      out.any_request = true;
      for (const auto& a : sc.agents) {
        if (a.id != r.agent) continue;
        auto& w = wp_W[a.id];
        for (const auto& p : r.waypoints_A) w.push_back((a.T_W_A * p).head<2>());
      }
    }
    for (auto& e : engine.take_events()) out.events.push_back(e);
  }
  out.submaps = engine.submaps();
  out.candidates = engine.candidates();
  out.stats = engine.stats();
  for (const auto& a : sc.agents) out.T_W_A[a.id] = a.T_W_A;
  for (const auto& e : out.events) {
    if (e.kind != MergeEvent::Kind::kMerged) continue;
    const Eigen::Isometry3d truth = out.T_W_A[e.a.agent].inverse() * out.T_W_A[e.b.agent];
    const Eigen::Isometry3d D = truth.inverse() * e.T_Aa_Ab;
    const double te = D.translation().norm();
    const double re = Eigen::AngleAxisd(D.linear()).angle() * 180.0 / std::numbers::pi;
    out.worst_merge_translation_error_m = std::max(out.worst_merge_translation_error_m, te);
    out.worst_merge_rotation_error_deg = std::max(out.worst_merge_rotation_error_deg, re);
    if (te > 1.0 || re > 5.0) ++out.wrong_merges;
  }
  return out;
}

// A 40 m x 30 m garage with unique clutter; agent 2 drives part of agent 1's loop the other way round.
inline Scenario overlap_scenario() {
  Scenario sc;
  sc.world.add_room(0, 0, 40, 30);
  const std::vector<Eigen::Vector4d> lanes = {{2, 3, 38, 7}, {33, 3, 37, 27}, {2, 23, 38, 27}};
  sc.world.add_clutter(0.5, 0.5, 39.5, 29.5, 70, 21, lanes);
  ScriptedAgent a1;
  a1.id = 1;
  a1.T_W_A = planar(5, 5, 0.0);
  a1.route_W = {{35, 5}, {35, 25}, {10, 25}};
  ScriptedAgent a2;
  a2.id = 2;
  a2.T_W_A = planar(15, 25, 0.3);
  a2.route_W = {{35, 25}, {35, 5}, {5, 5}};
  sc.agents = {a1, a2};
  sc.duration_s = 150;
  return sc;
}

// Aliasing: two identical closed rooms far apart (like two identical floors), each opening into a
// different annex. Agent 1 starts in room 1, agent 2 in room 2; their room scans match, nothing else does.
inline Scenario aliased_scenario() {
  Scenario sc;
  for (int floor = 0; floor < 2; ++floor) {
    const double oy = floor * 100.0;
    sc.world.add_room(0, oy + 0, 10, oy + 8, {{1, oy + 4, 2.0}});
    sc.world.add_clutter(0.3, 0.3, 9.7, 7.7, 8, 5, {Eigen::Vector4d(-1, 2.5, 11, 5.5)}, Eigen::Vector2d(0, oy));
    sc.world.add_room(10.2, oy - 6, 34, oy + 14, {{3, oy + 4, 2.0}});
    sc.world.add_clutter(11, oy - 5.5, 33.5, oy + 13.5, 35, 100 + floor,
                         {Eigen::Vector4d(9, oy + 2.5, 33, oy + 5.5), Eigen::Vector4d(22, oy + 2.5, 26, oy + 13)});
  }
  ScriptedAgent a1;
  a1.id = 1;
  a1.T_W_A = planar(1, 4, 0.0);
  a1.route_W = {{24, 4}, {24, 12}};
  ScriptedAgent a2;
  a2.id = 2;
  a2.T_W_A = planar(1.5, 104, 0.0);
  a2.route_W = {{30, 104}};
  sc.agents = {a1, a2};
  sc.duration_s = 150;
  return sc;
}

}  // namespace muitare::test
