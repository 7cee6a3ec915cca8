#include "tools/merge-replay/replay.hpp"

#include <array>
#include <deque>
#include <map>
#include <string>

#include "server/cli/process_report.hpp"
#include "server/link/server_link.hpp"
#include "shared/bus/text/frame_text.hpp"

namespace muitare::tools {

namespace {

// Hands the log's frames to the link; what the link sends (flow control, paths) goes nowhere: the log
// already holds what the real server answered.
class ReplayPort : public can::Port {
 public:
  void push(const can::Frame& f, TimeUs t) { queue_.emplace_back(f, t); }
  can::SendResult send(const can::Frame&, TimeUs) override {
    ++counters_.tx_frames;
    return can::SendResult::kSent;
  }
  can::ReceiveResult receive(can::Frame& out, TimeUs* t) override {
    if (queue_.empty()) return can::ReceiveResult::kEmpty;
    out = queue_.front().first;
    if (t != nullptr) *t = queue_.front().second;
    queue_.pop_front();
    ++counters_.rx_frames;
    return can::ReceiveResult::kFrame;
  }
  const can::PortCounters& counters() const override { return counters_; }

 private:
  std::deque<std::pair<can::Frame, TimeUs>> queue_;
  can::PortCounters counters_;
};

}  // namespace

ReplayResult replay_log(std::istream& log, const server::merge::MergeConfig& config, double update_period_s) {
  using namespace server::merge;
  ReplayResult out;
  ReplayPort port;
  server::LinkConfig link_cfg;
  link_cfg.agent_timeout_s = 1e9;  // an offline replay never loses an agent to wall time
  server::ServerLink link(port, link_cfg);
  MergeEngine engine(config);
  std::map<server::AgentId, Eigen::Isometry3d> keyframe_pose;  // latest T_A_S per agent

  auto poses = [&]() {
    std::vector<AgentPose> p;
    for (const auto& [agent, T] : keyframe_pose) {
      AgentPose ap{agent, T};
      if (const auto* rec = link.registry().find(agent); rec != nullptr && rec->has_pose) {
        ap.T_A_B = Eigen::Isometry3d::Identity();
        ap.T_A_B.linear() = Eigen::AngleAxisd(rec->yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
        ap.T_A_B.translation() = Eigen::Vector3d(rec->x, rec->y, rec->z);
      }
      p.push_back(ap);
    }
    return p;
  };
  double log_time_s = 0;  // the log's own clock (absolute), for the judges
  auto drain = [&]() {
    for (auto& kf : link.take_keyframes()) {
      ++out.keyframes;
      if (engine.add_keyframe(kf) == server::KeyframeVerdict::kAccepted) {
        keyframe_pose[kf.agent] = kf.T_A_S;
        out.segment_times[server::SegmentId{kf.agent, kf.session}].keyframes.emplace_back(log_time_s,
                                                                                        kf.T_A_S.translation());
      }
    }
  };
  std::map<server::AgentId, std::array<double, 4>> last_pose;
  // Only a new OdometryPose: the log time of the frame that brought it is its time.
  auto sample_odometry = [&]() {
    for (const auto& [segment, T_A_B] : server::cli::changed_odometry_poses(link.registry(), last_pose))
      out.segment_times[segment].odometry.add(log_time_s, T_A_B);
  };

  std::string line;
  bool started = false;
  TimeUs t_first = 0, now = 0;
  double last_update_s = -1e300;
  while (std::getline(log, line)) {
    ++out.lines;
    if (line.empty() || line[0] == '#') continue;
    TimeUs t = 0;
    char iface[32];
    can::Frame f{};
    bus::ErrorText err;
    if (bus::parse_log_line(line, t, iface, sizeof iface, f, &err) != Status::kOk) {
      ++out.bad_lines;
      continue;
    }
    if (!started) {
      t_first = t;
      started = true;
    }
    if (t < t_first) t = t_first;  // a clock step back in the log: keep time monotonic
    now = std::max(now, t - t_first);
    log_time_s = static_cast<double>(t_first + now) * 1e-6;
    ++out.frames;
    port.push(f, now);
    link.poll(now);
    drain();
    sample_odometry();
    const double now_s = static_cast<double>(now) * 1e-6;
    if (now_s - last_update_s >= update_period_s) {
      engine.update(now_s, poses());
      last_update_s = now_s;
      for (auto& e : engine.take_events()) out.events.push_back(e);
    }
  }
  // Flush keyframes still waiting for chunks (the assembler delivers them after its timeout).
  for (int i = 1; i <= 2; ++i) {
    now += static_cast<TimeUs>((link_cfg.keyframe_timeout_s + 1.0) * 1e6);
    link.poll(now);
    drain();
  }
  engine.update(static_cast<double>(now) * 1e-6, poses());
  for (auto& e : engine.take_events()) out.events.push_back(e);
  out.log_start_s = static_cast<double>(t_first) * 1e-6;
  out.submaps = engine.submaps();
  out.candidates = engine.candidates();
  out.stats = engine.stats();
  out.link_decode_errors = link.counters().decode_errors;
  out.isotp_failures = link.counters().isotp_failures;
  out.keyframes_partial = link.assembler_counters().keyframes_partial;
  return out;
}

}  // namespace muitare::tools
