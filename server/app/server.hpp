// The server's main loop, as a library: link -> mapping -> merging -> exploration -> link.
// Used in-process by the simulation run (one call of step() per simulated tick) and by the
// muitare-server process. Frames: each agent's keyframes arrive in its own A_i; sub-maps live in the frame
// M of their anchor; paths are planned in M and sent in each agent's A_i. The world frame never appears,
// except through the optional oracle (set_oracle), which simulation runs use for an oracle-merge baseline.
#pragma once

#include <Eigen/Geometry>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <vector>

#include "server/app/strategy.hpp"
#include "server/explore/explore_config.hpp"
#include "server/explore/submap_planner.hpp"
#include "server/link/server_link.hpp"
#include "server/mapping/keyframe_store.hpp"
#include "server/merge/merge_engine.hpp"
#include "server/report/merge_candidates.hpp"

namespace muitare::server {

struct ServerConfig {
  Strategy strategy = Strategy::kMuiTare;
  bool oracle_merge = false;          // all agents in one sub-map with the transforms given by set_oracle()
  LinkConfig link;
  merge::MergeConfig merge;
  explore::ExploreConfig explore;
  double replan_period_s = 1.0;       // plan and send paths this often (and on merges)
  bool start_agents = true;           // send kStart to every agent whose heartbeat says idle,
  double start_retry_s = 1.0;         // again this often while its heartbeats still say idle (lost kStart)
  // kStart to an agent whose heartbeats say exploring but of whose session the server holds no
  // keyframe this long after it joined (and again this often while so; 5 s: a first keyframe may take
  // the agent's 2 s re-send window plus the server's 2 s wait to be delivered partial under loss; 3 s
  // fired once in two of 24 rooms runs at 10 % loss): a restarted server meets agents
  // that follow an earlier server's path, send no keyframes standing and refuse its path numbers; the
  // agent answers a kStart while exploring with a keyframe and takes the new server's paths (docs/faults.md).
  // 0 = never.
  double unheard_start_s = 5.0;
  // Waypoints sent per path (<= protocol::kMaxWaypoints). The plan is refreshed every replan period and
  // a robot drives at most 1.5 m/s, so the first ~24 m of a ~1 m-spaced path are all it can use
  // before the next one; a shorter message (6 CAN FD frames instead of up to 29) is also far likelier
  // to arrive whole on a lossy bus (0.9^7 = 48 % per try at 10 % frame loss, 4.7 % for 29 frames).
  size_t max_path_waypoints = 24;
};

// A merge as the server saw it, with its estimate (errors against ground truth are the caller's).
struct MergeRecordEstimate {
  double time_s = 0;
  SegmentId a, b;
  Eigen::Isometry3d T_Aa_Ab = Eigen::Isometry3d::Identity();  // b's frame into a's
  double verification_distance_m = 0;
};

struct ServerStats {
  std::vector<double> plan_local_ms;   // one sample per submap plan call
  std::vector<double> plan_global_ms;
  std::vector<double> merge_ms;        // per keyframe added to the merge engine
  uint64_t keyframes = 0;
  uint64_t keyframes_rejected = 0;
  uint64_t paths_sent = 0;
  uint64_t planner_rebuilds = 0;
  uint64_t starts_sent = 0;     // kStart commands, the first per session included
  uint64_t starts_resent = 0;   // of those, repeats for an agent still idle (its kStart was lost)
  uint64_t starts_unheard = 0;  // of those, to an exploring agent of which no keyframe came (restarted server)
  uint64_t paths_blocked = 0;   // agents that gave a path up (PathEvent kBlocked): each replans at once
  uint64_t blocked_stretches = 0;  // of those, the stretch ahead was kept as a temporary cost in its plans
};

class Server {
 public:
  Server(const ServerConfig& config, can::Port& port);
  ~Server();

  // Oracle-merge mode: the true pose of agent's frame A_i (this session) in any common frame.
  void set_oracle(AgentId agent, uint16_t session, const Eigen::Isometry3d& T_common_A);

  // Reads the bus, ingests keyframes, and at the replan period merges, plans and sends paths.
  void step(TimeUs now);

  // Read-outs for reports.
  const std::vector<MergeRecordEstimate>& merges() const { return merges_; }
  std::optional<double> exploration_complete_time_s() const { return complete_time_s_; }
  bool all_agents_done() const { return all_done_; }
  int submap_count() const;
  const ServerStats& stats() const { return stats_; }
  const ServerLink& link() const { return *link_; }
  const KeyframeStore& keyframes() const { return store_; }
  double verification_distance_m() const;
  // What became of the candidate connections so far (all zero in oracle-merge mode).
  MergeCandidateCounts merge_candidate_counts() const;
  // Every stored keyframe's points in the frame of the largest sub-map (the one with most segments),
  // with the segment each came from; segments outside that sub-map are left out.
  struct MapPoint {
    Eigen::Vector3f p;
    SegmentId segment;
  };
  std::vector<MapPoint> largest_submap_points(double voxel_m) const;

 private:
  struct SubmapView {
    uint32_t id = 0;
    std::map<SegmentId, Eigen::Isometry3d> T_M_A;  // members
  };
  struct PlannerSlot {
    std::set<SegmentId> members;
    std::map<SegmentId, Eigen::Isometry3d> T_M_A;
    std::unique_ptr<explore::SubmapPlanner> planner;
  };

  std::vector<SubmapView> current_submaps() const;
  void ingest(const Keyframe& kf);
  void sync_planners(const std::vector<SubmapView>& submaps);
  void plan_and_send(double now_s, const std::vector<SubmapView>& submaps);
  std::optional<Eigen::Isometry3d> agent_pose_A(AgentId agent) const;
  // PathEvent kBlocked of agent: its planner keeps the stretch ahead of its pose as a temporary cost.
  bool note_blocked_stretch(AgentId agent, double now_s);
  void start_idle_agents(TimeUs now);
  void start_unheard_agents(TimeUs now);
  void send_waypoints_A(AgentId agent, const std::vector<Eigen::Vector3d>& waypoints_A, uint8_t flags);

  ServerConfig config_;
  std::unique_ptr<ServerLink> link_;
  KeyframeStore store_;
  std::unique_ptr<merge::MergeEngine> merge_;
  std::map<SegmentId, Eigen::Isometry3d> oracle_;
  std::map<uint32_t, PlannerSlot> planners_;  // by sub-map id
  std::map<AgentId, uint16_t> session_of_;
  struct StartSent {
    uint16_t session = 0;
    double time_s = 0;
  };
  std::map<AgentId, StartSent> start_sent_;  // the last kStart per agent
  std::map<AgentId, double> heard_since_s_;  // when the agent's current session was first heard (joined, rebooted)
  std::vector<MergeRecordEstimate> merges_;
  std::optional<double> complete_time_s_;
  bool all_done_ = false;
  double last_plan_s_ = -1e300;
  bool replan_now_ = false;
  ServerStats stats_;
};

}  // namespace muitare::server
