#include "sim/runner/sim_run.hpp"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <optional>
#include <stdexcept>
#include <utility>

#include "firmware/core/agent.hpp"
#include "server/app/server.hpp"
#include "server/report/map_files.hpp"
#include "server/report/merge_error.hpp"
#include "shared/bus/mem/mem_bus.hpp"
#include "shared/bus/text/frame_text.hpp"
#include "sim/picture/top_view.hpp"
#include "sim/runner/path_tap.hpp"
#include "sim/runner/stuck_detector.hpp"
#include "sim/simulation.hpp"

namespace muitare::sim {
namespace {

// The firmware's drive port in simulation: the command goes straight to the vehicle model.
class SimDrive final : public firmware::Drive {
 public:
  SimDrive(Simulation& sim, int robot) : sim_(sim), robot_(robot) {}
  void command(float forward_mps, float yaw_rate_rps) override {
    sim_.set_velocity_command(robot_, forward_mps, yaw_rate_rps);
  }

 private:
  Simulation& sim_;
  int robot_;
};

// Task timing in nanoseconds of the host's steady clock (reported, never fed back into the run).
class SteadyTicks final : public firmware::TickSource {
 public:
  uint32_t now_ticks() override {
    return static_cast<uint32_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                     std::chrono::steady_clock::now().time_since_epoch())
                                     .count());
  }
};

std::string default_name(const RunOptions& o) {
  std::string world = o.scenario.world;
  for (char& c : world)
    if (c == '/' || c == ':' || c == ' ') c = '_';
  return world + "-" + server::to_string(o.strategy) + (o.oracle_merge ? "-oracle" : "") + "-" +
         std::to_string(o.scenario.robots) + "-s" + std::to_string(o.scenario.seed);
}

// The run's CAN traffic as a candump log (can-utils' `candump -l` format, read by canplayer and
// log2asc), stamped with simulated time. A listening port on the bus sees every frame a receiver sees
// (lost frames are not on the log, duplicates are twice), as candump on a real bus would.
// Simulated time 0 is written as 1000000000.000000 (2001-09-09 01:46:40 UTC), a fixed epoch so the log
// of a seed is always the same: log2asc takes a zero seconds field for "no start time yet" and repeats
// its header on every line.
class CandumpLog {
 public:
  CandumpLog(bus::MemBus& bus, const std::string& path) : path_(path), file_(std::fopen(path.c_str(), "w")) {
    if (file_ == nullptr) throw std::invalid_argument("cannot write the candump log '" + path + "'");
    port_ = bus.attach();
  }
  ~CandumpLog() {
    if (file_ != nullptr) std::fclose(file_);
  }
  CandumpLog(const CandumpLog&) = delete;
  CandumpLog& operator=(const CandumpLog&) = delete;

  // Writes every frame received so far; call after each bus advance (the port's queue is bounded).
  void drain() {
    can::Frame f{};
    TimeUs stamp = 0;
    char line[bus::kFrameTextMax + 64];
    while (port_->receive(f, &stamp) == can::ReceiveResult::kFrame) {
      bus::format_log_line(kEpochUs + stamp, kIface, f, line, sizeof(line));
      std::fputs(line, file_);
      std::fputc('\n', file_);
      ++frames_;
    }
  }
  // Closes the file; returns a problem when something could not be written.
  std::string close() {
    if (file_ == nullptr) return {};
    const bool bad = std::ferror(file_) != 0;
    const bool close_failed = std::fclose(file_) != 0;
    file_ = nullptr;
    return bad || close_failed ? "candump log '" + path_ + "': write failed" : std::string();
  }
  uint64_t frames() const { return frames_; }
  const std::string& path() const { return path_; }
  static constexpr const char* kIface = "simcan0";
  static constexpr TimeUs kEpochUs = 1000000000ull * 1000000ull;

 private:
  std::string path_;
  std::FILE* file_;
  std::unique_ptr<bus::MemPort> port_;
  uint64_t frames_ = 0;
};

}  // namespace

struct SimRun::Impl {
  struct Robot {
    std::unique_ptr<bus::MemPort> port;
    std::unique_ptr<PathTap> tap;  // the firmware's view of its port: watches (and may corrupt) its paths
    std::unique_ptr<SimDrive> drive;
    std::unique_ptr<firmware::Agent> agent;
    firmware::AgentConfig config;
    uint16_t session = 1;
    Eigen::Isometry3d T_A0_Acur = Eigen::Isometry3d::Identity();  // reboots move the odometry origin
    std::vector<double> reboot_times;
    uint32_t checked_seq = 0;        // the follower's sequence number last compared with the tap's record
    bool checked_any = false;
    uint64_t corrupt_paths_acted_on = 0;
    bool reaches_explorable = true;  // its start is on the explorable space's drivable ground
  };
  // A reboot and what became of it: when the server saw the new session, when it was merged again.
  struct RebootRecord {
    int robot = 0;
    double time_s = 0;
    uint16_t session = 0;
    std::optional<double> rejoined_s;
    std::optional<double> merged_s;
  };

  RunOptions options;
  std::unique_ptr<Simulation> sim;
  std::unique_ptr<bus::MemBus> bus;
  std::unique_ptr<bus::MemPort> server_port;
  std::unique_ptr<server::Server> server;
  std::unique_ptr<CandumpLog> candump;  // attached after every node, so node ids do not move
  std::vector<Robot> robots;
  std::map<std::pair<int, uint32_t>, Eigen::Isometry3d> T_W_segment;  // (node, session) -> true T_W_A
  // (node, session) -> its drift-absorbing frame W(t) = T_W_base(t) T_A_base(t)^-1, to judge merges at
  // their overlap (server/report/merge_error.hpp); sampled at 5 Hz.
  std::map<std::pair<int, uint32_t>, server::PoseTrack> drift_tracks;
  double next_drift_sample_s = 0;
  SteadyTicks ticks;
  std::chrono::steady_clock::time_point wall_start = std::chrono::steady_clock::now();
  std::vector<server::TimelineRow> timeline;
  double next_sample_s = 0;
  double best_explored = 0;
  double last_progress_s = 0;
  std::string end_reason;
  std::vector<std::pair<int, Eigen::Vector3d>> merge_marks;  // robot, its world position at the merge
  size_t merges_seen = 0;
  std::unique_ptr<StuckDetector> stuck;
  std::vector<RebootRecord> reboot_log;
  std::vector<std::string> problems;  // what the report must say about the scenario (agents walled in)

  explicit Impl(const RunOptions& o) : options(o) {
    if (options.scenario.robots < 1) throw std::invalid_argument("--agents must be at least 1");
    if (options.scenario.robots > protocol::kMaxAgents)
      throw std::invalid_argument("--agents must be at most " + std::to_string(protocol::kMaxAgents) +
                                  " (CAN node ids 1.." + std::to_string(protocol::kMaxAgents) + ")");
    if (!(options.time_cap_s > 0)) throw std::invalid_argument("time cap must be positive");
    if (options.bandwidth_bytes_per_s < 1000) throw std::invalid_argument("bandwidth budget must be >= 1000 B/s");
    if (options.name.empty()) options.name = default_name(options);
    sim = std::make_unique<Simulation>(options.scenario);

    bus::MemBusConfig bc;
    bc.fd_enabled = !options.classic_can;
    bc.rates.nominal_bps = static_cast<uint32_t>(options.nominal_bitrate);
    bc.rates.data_bps = static_cast<uint32_t>(options.classic_can ? options.nominal_bitrate : options.data_bitrate);
    bc.faults = options.faults;
    bus = std::make_unique<bus::MemBus>(bc);
    for (const auto& b : options.bus_offs) {
      if (!(b.start_s >= 0) || !(b.duration_s > 0) || !std::isfinite(b.start_s + b.duration_s))
        throw std::invalid_argument("bus-off period needs start >= 0 and duration > 0 seconds");
      bus->schedule_bus_off(static_cast<TimeUs>(b.start_s * 1e6), static_cast<TimeUs>((b.start_s + b.duration_s) * 1e6));
    }

    server::ServerConfig sc;
    sc.strategy = options.strategy;
    sc.oracle_merge = options.oracle_merge;
    sc.link.isotp.tx_dl = options.classic_can ? 8 : 64;
    sc.explore.seed = options.scenario.seed;
    sc.explore.completion_rule = options.completion_rule;
    // A run is deterministic for its seed: the routing solver stops on an iteration budget, with the
    // clock only as a far safety bound, so a slower machine plans the same routes.
    sc.explore.global_max_iterations = 100;
    sc.explore.global_time_limit_ms = 1000;
    server_port = bus->attach();
    server = std::make_unique<server::Server>(sc, *server_port);

    const Pose3f T_base_sensor = sim->T_base_sensor();
    robots.resize(static_cast<size_t>(sim->robot_count()));
    for (size_t i = 0; i < robots.size(); ++i) {
      Robot& r = robots[i];
      r.port = bus->attach();
      r.drive = std::make_unique<SimDrive>(*sim, static_cast<int>(i));
      r.tap = std::make_unique<PathTap>(*r.port, static_cast<protocol::NodeId>(i + 1), protocol::kServerNode,
                                        options.path_corruption_probability, options.scenario.seed);
      r.agent = std::make_unique<firmware::Agent>(*r.tap, *r.drive, &ticks);
      r.config.node_id = static_cast<uint8_t>(i + 1);
      r.config.session = r.session;
      r.config.T_base_sensor = T_base_sensor;
      // The firmware is stepped once per physics step: its link task runs at that rate.
      r.config.scheduler.link_period_us = static_cast<TimeUs>(options.scenario.physics_dt_s * 1e6);
      r.config.link.can_fd = !options.classic_can;
      r.config.safety.enabled = options.firmware_safety;
      r.config.link.bandwidth_bytes_per_s = options.bandwidth_bytes_per_s;
      r.config.link.keyframe_stream = options.keyframe_stream;
      if (r.agent->init(r.config, 0) != Status::kOk) throw std::invalid_argument("firmware configuration rejected");
      for (const auto& f : options.reboots)
        if (f.robot == static_cast<int>(i)) r.reboot_times.push_back(f.time_s);
      register_segment(i);
    }
    stuck = std::make_unique<StuckDetector>(static_cast<int>(robots.size()), options.stuck);
    check_reachability();
    if (!options.candump_path.empty() || options.write_candump) {
      std::string path = options.candump_path;
      if (path.empty()) {
        const std::string dir = options.out_dir + "/" + options.name;
        std::error_code ec;
        std::filesystem::create_directories(dir, ec);
        if (ec) throw std::invalid_argument("cannot create the report folder '" + dir + "': " + ec.message());
        path = dir + "/can.log";
      }
      candump = std::make_unique<CandumpLog>(*bus, path);
    }
  }

  // An agent whose start is not connected to the explorable space (walled in) cannot do its share:
  // say so in the report from the start instead of leaving a low explored share unexplained.
  void check_reachability() {
    const FreeSpaceGraph& fs = sim->free_space();
    for (size_t i = 0; i < robots.size(); ++i) {
      const int cell = fs.cell_at(sim->T_W_base(static_cast<int>(i)).translation() + Eigen::Vector3d(0, 0, 0.3));
      const int comp = cell >= 0 ? fs.cells()[static_cast<size_t>(cell)].component : -1;
      robots[i].reaches_explorable = comp >= 0 && comp == fs.main_component();
      if (!robots[i].reaches_explorable) {
        const double area = comp >= 0 ? fs.component_size(comp) * 0.25 : 0.0;
        char text[200];
        std::snprintf(text, sizeof(text),
                      "agent %zu is walled in: its start is not connected to the explorable space (it can reach %.0f m2 of ground)",
                      i + 1, area);
        problems.emplace_back(text);
      }
    }
  }

  void register_segment(size_t i) {
    Robot& r = robots[i];
    const Eigen::Isometry3d T_W_A = sim->T_W_Ai(static_cast<int>(i)) * r.T_A0_Acur;
    T_W_segment[{static_cast<int>(i + 1), r.session}] = T_W_A;
    if (options.oracle_merge) server->set_oracle(static_cast<uint8_t>(i + 1), r.session, T_W_A);
  }

  // A reboot: the firmware restarts with a new session and its odometry origin moves to where it is.
  void reboot(size_t i, TimeUs now) {
    Robot& r = robots[i];
    r.T_A0_Acur = sim->odometry_T_Ai_base(static_cast<int>(i));
    ++r.session;
    r.config.session = r.session;
    r.agent = std::make_unique<firmware::Agent>(*r.tap, *r.drive, &ticks);
    r.agent->init(r.config, now);
    r.tap->forget_paths();
    r.checked_any = false;
    sim->set_velocity_command(static_cast<int>(i), 0, 0);
    register_segment(i);
    stuck->restart(static_cast<int>(i), sim->sim_time(), sim->T_W_base(static_cast<int>(i)).translation());
    reboot_log.push_back({static_cast<int>(i), sim->sim_time(), r.session, std::nullopt, std::nullopt});
  }

  Pose3f odometry_now(size_t i, const Pose3f& T_A0_base) const {
    if (robots[i].session == 1) return T_A0_base;
    return to_pose3f(robots[i].T_A0_Acur.inverse() * to_isometry(T_A0_base));
  }

  void step() {
    sim->step();
    const TimeUs now = sim->sim_time_us();
    const double t = sim->sim_time();
    for (size_t i = 0; i < robots.size(); ++i) {
      Robot& r = robots[i];
      for (auto it = r.reboot_times.begin(); it != r.reboot_times.end();) {
        if (t >= *it) {
          reboot(i, now);
          it = r.reboot_times.erase(it);
        } else {
          ++it;
        }
      }
      for (const LidarChunk& c : sim->take_lidar(static_cast<int>(i))) {
        r.agent->on_odometry(odometry_now(i, c.T_Ai_base), c.stamp_us);
        r.agent->on_scan_chunk(c.points.data(), c.points.size(), c.stamp_us);
        if (c.ends_scan) r.agent->on_end_of_scan(c.stamp_us);
      }
      r.agent->on_odometry(odometry_now(i, sim->odometry(static_cast<int>(i))), now);
    }
    if (t >= next_drift_sample_s) {
      next_drift_sample_s = t + 0.2;
      for (size_t i = 0; i < robots.size(); ++i) {
        const Eigen::Isometry3d T_A_B = to_isometry(odometry_now(i, sim->odometry(static_cast<int>(i))));
        drift_tracks[{static_cast<int>(i + 1), robots[i].session}].add(
            t, server::drift_frame(sim->T_W_base(static_cast<int>(i)), T_A_B));
      }
    }
    bus->advance_to(now);
    if (candump) candump->drain();
    for (auto& r : robots) {
      r.agent->step(now);
      check_followed_path(r);
    }
    server->step(now);
    track_reboots(t);

    const auto& merges = server->merges();
    for (; merges_seen < merges.size(); ++merges_seen) {
      const int robot = merges[merges_seen].a.agent - 1;
      if (robot >= 0 && robot < static_cast<int>(robots.size()))
        merge_marks.emplace_back(robot, sim->T_W_base(robot).translation());
    }
    const double explored = sim->explored_explorable_volume_m3();
    if (explored > best_explored + 1.0) {
      best_explored = explored;
      last_progress_s = t;
    }
    if (t >= next_sample_s) {
      next_sample_s += 1.0;
      for (size_t i = 0; i < robots.size(); ++i)
        stuck->update(static_cast<int>(i), t, sim->T_W_base(static_cast<int>(i)).translation(),
                      robots[i].tap->has_path() && robots[i].tap->last_was_stop());
      server::TimelineRow row;
      row.t_s = t;
      row.explored_m3 = explored;
      row.merges = static_cast<int>(merges.size());
      row.submaps = server->submap_count();
      row.bus_load_pct = bus->load_percent_window();
      row.keyframes = static_cast<double>(server->stats().keyframes);
      timeline.push_back(row);
    }
  }

  // A robot acts on the path its follower accepted: that path must not be one the tap corrupted.
  void check_followed_path(Robot& r) {
    const firmware::PathFollower& f = r.agent->follower();
    if (!f.has_seq() || (r.checked_any && f.seq() == r.checked_seq)) return;
    r.checked_any = true;
    r.checked_seq = f.seq();
    if (r.tap->corrupted(f.seq())) ++r.corrupt_paths_acted_on;
  }

  void track_reboots(double t) {
    for (auto& rb : reboot_log) {
      const auto agent = static_cast<server::AgentId>(rb.robot + 1);
      if (!rb.rejoined_s) {
        const auto* rec = server->link().registry().find(agent);
        if (rec != nullptr && rec->session == rb.session && rec->online) rb.rejoined_s = t;
      }
      if (!rb.merged_s)
        for (const auto& m : server->merges())
          if ((m.a.agent == agent && m.a.session == rb.session) || (m.b.agent == agent && m.b.session == rb.session)) {
            rb.merged_s = m.time_s;
            break;
          }
    }
  }

  bool finished() {
    const double t = sim->sim_time();
    if (!end_reason.empty()) return true;
    if (server->all_agents_done()) end_reason = "complete";
    else if (auto c = server->exploration_complete_time_s(); c && t - *c > options.linger_after_complete_s)
      end_reason = "complete (agents still returning)";
    else if (t >= options.time_cap_s) end_reason = "time cap";
    else if (stuck->any_stuck() && stuck->all_stuck_or_done()) end_reason = "all agents stuck or done";
    else if (t - last_progress_s > options.no_progress_limit_s) end_reason = "no progress";
    return !end_reason.empty();
  }

  // What the system did about the faults: the firmware's refused sends and safety stops, the server's
  // partial keyframes and link failures, the sessions it saw and how many of them were merged.
  nlohmann::json fault_response_json() const {
    uint64_t tx_failures = 0, watchdog_stops = 0, rejected_malformed = 0, rejected_stale = 0;
    uint64_t paths_corrupted = 0, acted_on_corrupt = 0;
    // The firmware's side of the keyframe chunk acknowledgement (session 5) and its unplanned keyframes.
    uint64_t chunks_resent = 0, chunks_acked = 0, keyframes_acked = 0, keyframes_given_up = 0;
    uint64_t keyframe_acks_ignored = 0, without_motion = 0, paths_duplicate = 0, starts_while_exploring = 0;
    for (const auto& r : robots) {
      const auto& k = r.agent->counters().keyframe;
      chunks_resent += k.chunks_resent;
      chunks_acked += k.chunks_acked;
      keyframes_acked += k.keyframes_acked;
      keyframes_given_up += k.keyframes_given_up;
      keyframe_acks_ignored += k.acks_ignored;
      without_motion += k.made_without_motion;
      starts_while_exploring += k.starts_while_exploring;
      paths_duplicate += r.agent->counters().follower.paths_duplicate;
    }
    for (const auto& r : robots) {
      paths_corrupted += r.tap->tap_counters().paths_corrupted;
      acted_on_corrupt += r.corrupt_paths_acted_on;
      const auto& c = r.agent->counters();
      tx_failures += c.link.tx_failures;
      watchdog_stops += c.follower.watchdog_stops;
      rejected_malformed += c.follower.paths_rejected_malformed;
      rejected_stale += c.follower.paths_rejected_stale;
    }
    int sessions_after_reboot = 0, merged_after_reboot = 0;
    for (const auto& [segment, T] : T_W_segment) {
      (void)T;
      if (segment.second <= 1) continue;
      ++sessions_after_reboot;
      for (const auto& m : server->merges())
        if ((m.a.agent == segment.first && m.a.session == segment.second) ||
            (m.b.agent == segment.first && m.b.session == segment.second)) {
          ++merged_after_reboot;
          break;
        }
    }
    nlohmann::json reboots = nlohmann::json::array();
    for (const auto& rb : reboot_log) {
      auto opt = [](const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(nullptr); };
      // The first merge of the new segment, and the first one that is right (against ground truth).
      std::optional<bool> first_wrong;
      std::optional<double> correct_s;
      const auto agent = static_cast<server::AgentId>(rb.robot + 1);
      for (const auto& m : server->merges()) {
        if (!((m.a.agent == agent && m.a.session == rb.session) || (m.b.agent == agent && m.b.session == rb.session)))
          continue;
        const bool wrong = merge_is_wrong(m);
        if (!first_wrong) first_wrong = wrong;
        if (!wrong && !correct_s) correct_s = m.time_s;
      }
      reboots.push_back({{"agent", rb.robot + 1},
                         {"time_s", rb.time_s},
                         {"session", rb.session},
                         {"rejoined_s", opt(rb.rejoined_s)},
                         {"merged_again_s", opt(rb.merged_s)},
                         {"merged_again_wrong", first_wrong ? nlohmann::json(*first_wrong) : nlohmann::json(nullptr)},
                         {"merged_again_correct_s", opt(correct_s)},
                         {"remerge_after_s", rb.merged_s ? nlohmann::json(*rb.merged_s - rb.time_s) : nlohmann::json(nullptr)}});
    }
    const auto& asm_c = server->link().assembler_counters();
    return {{"firmware_tx_failures", tx_failures},
            {"paths_corrupted_delivered", paths_corrupted},
            {"corrupt_paths_acted_on", acted_on_corrupt},
            {"reboots", reboots},
            {"firmware_watchdog_stops", watchdog_stops},
            {"firmware_paths_rejected_malformed", rejected_malformed},
            {"firmware_paths_rejected_stale", rejected_stale},
            {"server_keyframes_partial", asm_c.keyframes_partial},
            {"server_chunks_missing", asm_c.chunks_missing},
            {"server_duplicate_chunks", asm_c.duplicate_chunks},
            {"server_isotp_failures", server->link().counters().isotp_failures},
            // Session 9: the keyframe stream (--keyframe-transport stream; zeros otherwise). The transport named
            // is the one the agents used: on classic CAN they keep ISO-TP whatever keyframe_stream says.
            {"keyframe_transport", options.keyframe_stream && !options.classic_can ? "stream" : "isotp"},
            {"server_stream_frames", server->link().stream_counters().heads + server->link().stream_counters().data_frames},
            {"server_stream_bad_frames", server->link().stream_counters().bad_frames},
            {"server_stream_waited_for_head", server->link().stream_counters().waited_for_head},
            {"server_stream_dropped_waiting", server->link().stream_counters().dropped_waiting},
            {"sessions_after_reboot", sessions_after_reboot},
            {"sessions_after_reboot_merged", merged_after_reboot},
            // Session 5: what the exchanges of docs/faults.md repeated (keys only added).
            {"path_resends", server->link().path_delivery().resends},
            {"paths_acked", server->link().path_delivery().acked},
            {"paths_unacknowledged", server->link().path_delivery().unacknowledged},
            {"firmware_paths_duplicate", paths_duplicate},
            {"starts_resent", server->stats().starts_resent},
            {"starts_unheard", server->stats().starts_unheard},
            {"paths_blocked", server->stats().paths_blocked},
            {"blocked_stretches", server->stats().blocked_stretches},  // session 7: kept as a cost for 15 s
            {"firmware_starts_while_exploring", starts_while_exploring},
            {"isotp_duplicate_frames", server->link().isotp_counters().duplicate_frames},
            {"keyframes_without_motion", without_motion},
            {"server_keyframe_acks_sent", server->link().counters().keyframe_acks_sent},
            {"server_keyframes_complete", asm_c.keyframes_complete},
            {"server_keyframes_rejected", server->stats().keyframes_rejected},
            {"firmware_chunks_resent", chunks_resent},
            {"firmware_chunks_acked", chunks_acked},
            {"firmware_keyframes_acked", keyframes_acked},
            {"firmware_keyframes_given_up", keyframes_given_up},
            {"firmware_keyframe_acks_ignored", keyframe_acks_ignored}};
  }

  // A segment's keyframes stored by the merge's time, each with the segment's drift frame at its stamp
  // (sim time), for the judgement at the overlap.
  std::vector<server::JudgedKeyframe> judged_keyframes(const server::SegmentId& id, double until_s) const {
    std::vector<server::JudgedKeyframe> out;
    const server::Segment* seg = server->keyframes().segment(id);
    const auto track = drift_tracks.find({id.agent, id.session});
    if (seg == nullptr || track == drift_tracks.end()) return out;
    for (const auto& kf : seg->keyframes) {
      if (kf.stamp_s > until_s) break;
      if (const auto W = track->second.at(kf.stamp_s)) out.push_back({kf.position_A(), *W});
    }
    return out;
  }

  // A merge the server made, judged at its overlap (and against the true start poses of its two segments).
  server::MergeJudgement judge(const server::MergeRecordEstimate& m) const {
    std::optional<Eigen::Isometry3d> T_true_start;
    auto ta = T_W_segment.find({m.a.agent, m.a.session});
    auto tb = T_W_segment.find({m.b.agent, m.b.session});
    if (ta != T_W_segment.end() && tb != T_W_segment.end()) T_true_start = ta->second.inverse() * tb->second;
    return server::judge_merge(m.T_Aa_Ab, T_true_start, judged_keyframes(m.a, m.time_s), judged_keyframes(m.b, m.time_s));
  }
  bool merge_is_wrong(const server::MergeRecordEstimate& m) const {
    const server::MergeJudgement j = judge(m);
    return j.primary() != nullptr && j.primary()->wrong;
  }

  uint64_t path_frames_corrupted() const {
    uint64_t n = 0;
    for (const auto& r : robots) n += r.tap->tap_counters().frames_corrupted;
    return n;
  }

  nlohmann::json firmware_json(const Robot& r) const {
    const auto& c = r.agent->counters();
    auto task = [&](firmware::TaskId id) {
      const auto& s = r.agent->task_stats(id);
      return nlohmann::json{{"count", s.count},
                            {"max_us", s.max_ticks / 1000.0},
                            {"p99_us", s.p99_ticks() / 1000.0},
                            {"overruns", s.overruns},
                            {"late", s.late}};
    };
    return {{"node", r.config.node_id},
            {"session", r.session},
            {"keyframes_made", c.keyframe.made},
            {"keyframes_sent", c.keyframe.sent},
            {"keyframes_dropped_stale", c.keyframe.dropped_stale},
            {"keyframes_dropped_queue_full", c.keyframe.dropped_queue_full},
            {"keyframe_bytes_sent", c.keyframe.bytes_sent},
            {"paths_accepted", c.follower.paths_accepted},
            {"paths_seen_by_tap", r.tap->tap_counters().paths_seen},
            {"server_messages_started", r.tap->tap_counters().messages_started},
            {"server_message_frames_started", r.tap->tap_counters().frames_started},
            {"paths_rejected_malformed", c.follower.paths_rejected_malformed},
            {"paths_rejected_stale", c.follower.paths_rejected_stale},
            {"paths_rejected_not_running", c.follower.paths_rejected_not_running},
            {"paths_rejected_session", c.follower.paths_rejected_session},
            {"state_at_end", firmware::to_string(r.agent->state())},
            {"watchdog_stops", c.follower.watchdog_stops},
            {"can_frames_tx", c.link.frames_tx},
            {"can_tx_failures", c.link.tx_failures},
            {"isotp_errors", c.link.isotp_errors},
            {"scan_points_in", c.scan.points_in},
            {"scan_points_accepted", c.scan.accepted},
            {"safety",
             {{"obstacle_stops", c.safety.stops},
              {"slowdowns", c.safety.slowdowns},
              {"detours", c.safety.detours},
              {"completed_short", c.safety.completed_short},
              {"stalls", c.safety.stalls},
              {"backoffs", c.safety.backoffs},
              {"backoffs_rear_blocked", c.safety.backoffs_rear_blocked},
              {"paths_blocked", c.safety.paths_blocked},
              {"blocked_reports_failed", c.safety.blocked_reports_failed},
              {"obstacle_points_dropped", c.safety.points_dropped_full}}},
            {"tasks",
             {{"link", task(firmware::TaskId::kLink)},
              {"control", task(firmware::TaskId::kControl)},
              {"keyframe", task(firmware::TaskId::kKeyframe)},
              {"safety", task(firmware::TaskId::kSafety)}}}};
  }

  // Top view of the world (height-shaded, free space tinted) with each robot's true path, its start
  // (square) and the merge events (crosses, in the colour of the first agent of the merge).
  std::vector<std::string> write_trajectories(const std::string& dir) const {
    try {
      TopViewImage image(sim->world(), sim->ray_caster());
      image.draw_free_space(sim->free_space());
      for (size_t i = 0; i < robots.size(); ++i) {
        std::vector<Eigen::Vector2d> xy;
        for (const auto& p : sim->trajectory(static_cast<int>(i))) xy.emplace_back(p.x(), p.y());
        image.draw_path(xy, robot_colour(static_cast<int>(i)));
        if (!xy.empty()) image.draw_marker(xy.front(), robot_colour(static_cast<int>(i)), MarkerShape::kSquare, 8);
      }
      for (const auto& [robot, p] : merge_marks)
        image.draw_marker(p.head<2>(), Rgb{0, 0, 0}, MarkerShape::kCross, 10);
      image.write_png(dir + "/trajectories.png");
    } catch (const std::exception& e) {
      return {std::string("trajectories.png: ") + e.what()};
    }
    return {};
  }

  RunOutcome finish(bool write) {
    RunOutcome out;
    server::RunReport& rep = out.report;
    rep.strategy = std::string(server::to_string(options.strategy)) + (options.oracle_merge ? "+oracle" : "");
    rep.world = options.scenario.world;
    rep.agents = static_cast<int>(robots.size());
    rep.seed = options.scenario.seed;
    rep.sim_time_s = sim->sim_time();
    rep.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
    rep.exploration_time_s = server->exploration_complete_time_s();
    rep.explored_volume_m3 = sim->explored_explorable_volume_m3();
    rep.explorable_volume_m3 = sim->explorable_volume_m3();
    rep.end_reason = end_reason.empty() ? "stopped" : end_reason;
    for (const auto& m : server->merges()) {
      server::MergeRecord rec;
      rec.agents = {m.a.agent, m.b.agent};
      rec.time_s = m.time_s;
      rec.verification_distance_m = m.verification_distance_m;
      server::add_merge(rep, std::move(rec), judge(m));
    }
    const double secs = std::max(1e-9, rep.sim_time_s);
    for (const auto& r : robots) {
      rep.bandwidth_kBps_per_agent.push_back(static_cast<double>(r.port->stats().tx_payload_bytes) / secs / 1000.0);
      rep.firmware.push_back(firmware_json(r));
    }
    for (int i = 0; i < sim->robot_count(); ++i) rep.distance_per_agent_m.push_back(sim->robot_metrics(i).distance_m);
    rep.bus_load_pct = bus->load_percent_total();
    rep.plan_local_ms = server::summarize(server->stats().plan_local_ms);
    rep.plan_global_ms = server::summarize(server->stats().plan_global_ms);
    rep.verification_distance_m = server->verification_distance_m();
    rep.timeline = timeline;
    const auto& faults = bus->faults();
    const auto& link = server->link().counters();
    rep.extra = {{"oracle_merge", options.oracle_merge},
                 {"can", options.classic_can ? "classic" : "fd"},
                 {"bandwidth_budget_Bps_per_agent", options.bandwidth_bytes_per_s},
                 {"keyframes_received", server->stats().keyframes},
                 {"keyframes_rejected", server->stats().keyframes_rejected},
                 {"paths_sent", link.paths_sent},
                 {"link_decode_errors", link.decode_errors},
                 {"isotp_failures", link.isotp_failures},
                 {"merge_ms", server::to_json(server::summarize(server->stats().merge_ms))},
                 {"faults_injected",
                  {{"lost", faults.lost},
                   {"duplicated", faults.duplicated},
                   {"reordered", faults.reordered},
                   {"bus_off_periods", faults.bus_off_periods},
                   {"bus_off_scheduled", options.bus_offs.size()},
                   {"bus_off_dropped", faults.bus_off_dropped},
                   {"bus_off_refused", faults.bus_off_refused},
                   {"reboots", options.reboots.size()},
                   {"path_corruption_probability", options.path_corruption_probability},
                   {"path_frames_corrupted", path_frames_corrupted()}}}};
    rep.extra["fault_response"] = fault_response_json();
    if (candump) {
      rep.extra["candump"] = {{"path", candump->path()}, {"frames", candump->frames()}};
      if (auto e = candump->close(); !e.empty()) out.problems.push_back(e);
    }
    nlohmann::json isotp_results = nlohmann::json::object();
    const auto& iso = server->link().isotp_counters();
    for (size_t k = 1; k < protocol::isotp::kNResultCount; ++k)
      if (iso.results[k] > 0) isotp_results[protocol::isotp::to_string(static_cast<protocol::isotp::NResult>(k))] = iso.results[k];
    rep.extra["server_isotp_failures_by_result"] = isotp_results;
    nlohmann::json robots_json = nlohmann::json::array();
    int robot_contact_onsets = 0;
    double robot_contact_s = 0;
    for (int i = 0; i < sim->robot_count(); ++i) {
      const auto m = sim->robot_metrics(i);
      robot_contact_onsets += m.robot_contacts;
      robot_contact_s += m.robot_contact_s;
      const AgentProgressState& p = stuck->state(i);
      robots_json.push_back({{"collisions", m.collisions},
                             {"robot_contacts", m.robot_contacts},
                             {"robot_contact_s", m.robot_contact_s},
                             {"stuck_time_s", m.stuck_time_s},
                             {"progress", to_string(p.state)},
                             {"stuck", p.state == AgentProgress::kStuck},
                             {"stuck_since_s", p.state == AgentProgress::kStuck ? nlohmann::json(p.stuck_since_s) : nlohmann::json(nullptr)},
                             {"no_progress_s", p.stuck_total_s},
                             {"stuck_periods", p.stuck_periods},
                             {"reaches_explorable", robots[static_cast<size_t>(i)].reaches_explorable}});
    }
    rep.extra["robots"] = robots_json;
    out.merge_candidates = server->merge_candidate_counts();
    rep.extra["merge_candidates"] = server::to_json(out.merge_candidates);
    // Robot-robot contacts summed over robots: one contact between two robots counts for each of them.
    rep.extra["robot_contacts"] = {{"onsets", robot_contact_onsets}, {"seconds", robot_contact_s}};
    rep.extra["firmware_safety"] = options.firmware_safety;  // the agents' safety layer (--safety on)
    rep.extra["stuck_detection"] = {{"after_s", options.stuck.after_s}, {"radius_m", options.stuck.radius_m}};
    rep.extra["completion_rule"] = completion_rule_name(options.completion_rule);
    nlohmann::json stuck_agents = nlohmann::json::array();
    for (int i = 0; i < stuck->agents(); ++i)
      if (stuck->state(i).state == AgentProgress::kStuck) stuck_agents.push_back(i + 1);
    rep.extra["stuck_agents"] = stuck_agents;
    nlohmann::json said = problems;
    for (int i = 0; i < stuck->agents(); ++i)
      if (stuck->state(i).state == AgentProgress::kStuck) {
        char text[200];
        std::snprintf(text, sizeof(text), "agent %d is stuck: no displacement beyond %.1f m since %.0f s, and not told to stop",
                      i + 1, options.stuck.radius_m, stuck->state(i).stuck_since_s);
        said.push_back(text);
      }
    rep.extra["problems"] = said;

    if (!write) return out;
    out.dir = options.out_dir + "/" + options.name;
    out.problems = server::write_run_report(out.dir, rep);
    if (!out.problems.empty() && out.problems.front().rfind("cannot create", 0) == 0) return out;
    for (auto& p : write_trajectories(out.dir)) out.problems.push_back(p);
    if (options.write_map) {
      std::vector<server::AgentMapPoint> points;
      for (const auto& mp : server->largest_submap_points(0.2)) points.push_back({mp.p, static_cast<int>(mp.segment.agent)});
      for (auto& e : server::write_map_files(out.dir, points)) out.problems.push_back(e);
    }
    return out;
  }
};

SimRun::SimRun(const RunOptions& options) : impl_(std::make_unique<Impl>(options)) {}
SimRun::~SimRun() = default;
void SimRun::step() { impl_->step(); }
bool SimRun::finished() const { return impl_->finished(); }
double SimRun::sim_time_s() const { return impl_->sim->sim_time(); }
double SimRun::explored_m3() const { return impl_->sim->explored_explorable_volume_m3(); }
int SimRun::merges() const { return static_cast<int>(impl_->server->merges().size()); }
RunOutcome SimRun::finish() { return impl_->finish(true); }

RunOutcome run_simulation(const RunOptions& options) {
  SimRun run(options);
  const bool bar = options.progress && isatty(STDERR_FILENO);
  double next_bar = 0;
  while (!run.finished()) {
    run.step();
    if (bar && run.sim_time_s() >= next_bar) {
      next_bar += 5.0;
      std::fprintf(stderr, "\r  t=%6.0f s  explored %8.0f m3  merges %d   ", run.sim_time_s(), run.explored_m3(),
                   run.merges());
      std::fflush(stderr);
    }
  }
  if (bar) std::fprintf(stderr, "\n");
  return run.finish();
}

}  // namespace muitare::sim
