// muitare-agent: the agent firmware core as a Linux process on a CAN bus (hardware-in-loop runs).
//
//   muitare-agent --bus socketcan:vcan0|bus:NAME --node N [--session S] [--drive can|none]
//                 [--auto-start] [--watchdog-ms MS] [--bandwidth BYTES_PER_S] [--duration-s S]
//                 [--stats-s S] [--lidar vlp16:[ADDR:]PORT|none] [--lidar-mount inverted|upright]
//                 [--lidar-xyz X,Y,Z] [--keyframe-cm CM] [--safety on|off] [--can-filter on|off]
//                 [--keyframe-transport isotp|stream]
//
// The server link and (with --drive can) the drive controller node share the bus: velocity commands
// go to node 0x40+N, its WheelOdometry and Attitude (the drive board's IMU) are fused into the 3D
// odometry pose (firmware/core/drive/drive_odometry.hpp). The lidar is a Velodyne
// VLP-16 sending data packets over UDP (firmware/linux/vlp16_udp_source.hpp): its chunks and scan ends
// go into the core as the simulator's in-process run feeds them (sim/runner/sim_run.cpp). The default
// mount is the simulator's: upside down (its lidar turns counter-clockwise), 0.45 m above the base.
// --safety on turns on the core's safety layer (firmware/core/safety: obstacle stop, stall back-off, detour,
// blocked-path report; off by default as in the simulation runs, docs/firmware.md).
// --can-filter on (the default) gives the bus port acceptance filters for the only frames the agent acts
// on: from the server to this node or to all, and from this agent's drive to it. On SocketCAN the kernel
// then drops the other agents' keyframe streams and drives before they reach the process (no wake-up, no
// read per frame: in the QEMU VM that was most of an agent's CPU, docs/hil.md "Session 8"); the core
// ignored those frames anyway (LinkCounters::frames_rx_ignored). off: every frame, as before.
// --keyframe-transport stream sends keyframes as single CAN FD frames, each acknowledged and re-sent on
// its own (shared/protocol/keyframe_stream.hpp; a muitare-server of session 9 or later reads both);
// isotp (the default) as ISO-TP chunks.
// Runs until SIGINT/SIGTERM or --duration-s; prints a counter line to stderr every --stats-s.
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <poll.h>
#include <string>
#include <unistd.h>

#include "firmware/core/agent.hpp"
#include "firmware/core/drive/can_drive.hpp"
#include "firmware/linux/agent_can_filter.hpp"
#include "firmware/linux/split_port.hpp"
#include "firmware/linux/timing_line.hpp"
#include "firmware/linux/vlp16_udp_source.hpp"
#include "shared/bus/open_port.hpp"

namespace {

using namespace muitare;
using namespace muitare::firmware;

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

struct SteadyTicks : TickSource {
  uint32_t now_ticks() override {
    timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<uint32_t>(static_cast<uint64_t>(ts.tv_sec) * 1000000000ull + static_cast<uint64_t>(ts.tv_nsec));
  }
};

struct NullDrive : Drive {
  void command(float, float) override {}
};

struct MonotonicClock : Clock {
  TimeUs now_us() override { return bus::monotonic_now_us(); }
};

// The simulator's lidar mount (sim/simulation.cpp kSensorHeightAboveBase): 0.45 m above the base.
constexpr float kDefaultLidarHeightM = 0.45f;
// Chunks handed to the core per loop turn at most, so CAN keeps its turn during a packet flood.
constexpr int kMaxChunksPerTurn = 8;
// The loop sleeps until the agent's next task is due (at most a link period, 2 ms by default), never longer.
constexpr TimeUs kMaxSleepUs = 5000;

int usage(const char* why) {
  std::fprintf(stderr,
               "muitare-agent: %s\n"
               "usage: muitare-agent --bus socketcan:IF|bus:NAME --node N [--session S] [--drive can|none]\n"
               "                     [--auto-start] [--watchdog-ms MS] [--bandwidth B_PER_S] [--duration-s S]\n"
               "                     [--stats-s S] [--lidar vlp16:[ADDR:]PORT|none]\n"
               "                     [--lidar-mount inverted|upright] [--lidar-xyz X,Y,Z] [--keyframe-cm CM]\n"
               "                     [--safety on|off] [--can-filter on|off] [--keyframe-transport isotp|stream]\n",
               why);
  return 2;
}

bool parse_uint(const char* s, unsigned long max, unsigned long& out) {
  char* end = nullptr;
  out = std::strtoul(s, &end, 10);
  return end != s && *end == '\0' && out <= max;
}

bool parse_xyz(const char* s, Vec3f& out) {
  float v[3];
  char* end = nullptr;
  for (int k = 0; k < 3; ++k) {
    v[k] = std::strtof(s, &end);
    if (end == s || !(v[k] > -10.0f && v[k] < 10.0f)) return false;
    if (k < 2 && *end != ',') return false;
    s = end + 1;
  }
  if (*end != '\0') return false;
  out = Vec3f{v[0], v[1], v[2]};
  return true;
}

// Storage for the agent and the lidar source: static objects, as on the MCU (no heap once running).
alignas(Agent) unsigned char g_agent_storage[sizeof(Agent)];
alignas(linux_agent::Vlp16UdpSource) unsigned char g_lidar_storage[sizeof(linux_agent::Vlp16UdpSource)];

}  // namespace

int main(int argc, char** argv) {
  std::string bus;
  unsigned long node = 0, session = 0, watchdog_ms = 1000, bandwidth = 20000, duration_s = 0, stats_s = 5;
  unsigned long keyframe_cm = 0;  // 0: the firmware's default keyframe spacing
  bool auto_start = false, can_drive = true, safety = false, can_filter = true, keyframe_stream = false;
  std::string lidar_endpoint;  // empty: no lidar
  sensor::Vlp16ScanAssembler::Config lidar_cfg;
  lidar_cfg.mount = sensor::vlp16::Mount::kInverted;
  Vec3f lidar_xyz{0.0f, 0.0f, kDefaultLidarHeightM};
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const char* v = i + 1 < argc ? argv[i + 1] : nullptr;
    auto need = [&](unsigned long max, unsigned long& out) {
      if (v == nullptr || !parse_uint(v, max, out)) return false;
      ++i;
      return true;
    };
    if (a == "--bus" && v != nullptr) {
      bus = v;
      ++i;
    } else if (a == "--node") {
      if (!need(protocol::kMaxAgents, node)) return usage("--node takes 1..32");
    } else if (a == "--session") {
      if (!need(0xFFFF, session)) return usage("--session takes 1..65535");
    } else if (a == "--drive" && v != nullptr) {
      can_drive = std::string(v) == "can";
      if (!can_drive && std::string(v) != "none") return usage("--drive takes can or none");
      ++i;
    } else if (a == "--auto-start") {
      auto_start = true;
    } else if (a == "--watchdog-ms") {
      if (!need(600000, watchdog_ms)) return usage("--watchdog-ms takes 0..600000");
    } else if (a == "--bandwidth") {
      if (!need(10000000, bandwidth) || bandwidth == 0) return usage("--bandwidth takes 1..10000000");
    } else if (a == "--duration-s") {
      if (!need(86400 * 365, duration_s)) return usage("--duration-s takes seconds");
    } else if (a == "--stats-s") {
      if (!need(86400, stats_s)) return usage("--stats-s takes seconds");
    } else if (a == "--lidar" && v != nullptr) {
      const std::string l = v;
      if (l.rfind("vlp16:", 0) == 0) {
        linux_agent::UdpEndpoint e;
        lidar_endpoint = l.substr(6);
        if (linux_agent::parse_udp_endpoint(lidar_endpoint.c_str(), e) != Status::kOk)
          return usage("--lidar takes vlp16:[IPV4:]PORT or none");
      } else if (l == "none") {
        lidar_endpoint.clear();
      } else {
        return usage("--lidar takes vlp16:[IPV4:]PORT or none");
      }
      ++i;
    } else if (a == "--lidar-mount" && v != nullptr) {
      const std::string m = v;
      if (m == "inverted") lidar_cfg.mount = sensor::vlp16::Mount::kInverted;
      else if (m == "upright") lidar_cfg.mount = sensor::vlp16::Mount::kUpright;
      else return usage("--lidar-mount takes inverted or upright");
      ++i;
    } else if (a == "--lidar-xyz" && v != nullptr) {
      if (!parse_xyz(v, lidar_xyz)) return usage("--lidar-xyz takes X,Y,Z in metres (|v| < 10)");
      ++i;
    } else if (a == "--safety" && v != nullptr) {
      safety = std::string(v) == "on";
      if (!safety && std::string(v) != "off") return usage("--safety takes on or off");
      ++i;
    } else if (a == "--can-filter" && v != nullptr) {
      can_filter = std::string(v) == "on";
      if (!can_filter && std::string(v) != "off") return usage("--can-filter takes on or off");
      ++i;
    } else if (a == "--keyframe-transport" && v != nullptr) {
      keyframe_stream = std::string(v) == "stream";
      if (!keyframe_stream && std::string(v) != "isotp") return usage("--keyframe-transport takes isotp or stream");
      ++i;
    } else if (a == "--keyframe-cm") {
      if (!need(1000, keyframe_cm) || keyframe_cm < 10) return usage("--keyframe-cm takes 10..1000 (centimetres)");
    } else {
      return usage(("unknown or incomplete option " + a).c_str());
    }
  }
  if (bus.empty() || node == 0) return usage("--bus and --node are required");
  if (session == 0) session = (static_cast<unsigned long>(bus::monotonic_now_us()) ^ static_cast<unsigned long>(getpid())) % 0xFFFF + 1;

  bus::PortOptions port_options;
  if (can_filter) linux_agent::add_agent_can_filters(port_options, static_cast<protocol::NodeId>(node));
  bus::ErrorText err;
  std::unique_ptr<bus::PollablePort> port = bus::open_os_port(bus, port_options, &err);
  if (!port) {
    std::fprintf(stderr, "muitare-agent: cannot open %s: %s\n", bus.c_str(), err.c_str());
    return 1;
  }
  linux_agent::SplitPort split(*port, static_cast<uint8_t>(node));
  CanDrive drive_can(split, static_cast<uint8_t>(node));
  NullDrive drive_none;
  SteadyTicks ticks;
  Agent* agent = new (g_agent_storage) Agent(split, can_drive ? static_cast<Drive&>(drive_can) : drive_none, &ticks);

  AgentConfig cfg;
  cfg.node_id = static_cast<uint8_t>(node);
  cfg.session = static_cast<uint16_t>(session);
  cfg.auto_start = auto_start;
  cfg.watchdog_us = static_cast<TimeUs>(watchdog_ms) * 1000u;
  cfg.link.bandwidth_bytes_per_s = static_cast<uint32_t>(bandwidth);
  if (keyframe_cm > 0) cfg.keyframe.min_distance_m = static_cast<float>(keyframe_cm) * 0.01f;
  cfg.safety.enabled = safety;
  cfg.link.keyframe_stream = keyframe_stream;
  cfg.T_base_sensor.t = lidar_xyz;  // the rotation of the mount is the decoder's (lidar_cfg.mount)
  const TimeUs start = bus::monotonic_now_us();
  if (agent->init(cfg, start) != Status::kOk) {
    std::fprintf(stderr, "muitare-agent: invalid configuration\n");
    return 1;
  }
  MonotonicClock clock;
  linux_agent::Vlp16UdpSource* lidar = nullptr;
  if (!lidar_endpoint.empty()) {
    lidar = new (g_lidar_storage) linux_agent::Vlp16UdpSource(clock, lidar_cfg);
    char why[160] = {};
    if (lidar->open(lidar_endpoint.c_str(), why, sizeof why) != Status::kOk) {
      std::fprintf(stderr, "muitare-agent: cannot open lidar vlp16:%s: %s\n", lidar_endpoint.c_str(), why);
      lidar->~Vlp16UdpSource();
      agent->~Agent();
      return 1;
    }
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  std::fprintf(stderr, "muitare-agent: node %lu session %lu on %s (%s), drive %s, safety %s, keyframes %s, lidar %s%s%s\n", node,
               session, bus.c_str(), can_filter ? "filtered: server and own drive" : "every frame",
               can_drive ? "can" : "none", safety ? "on" : "off", keyframe_stream ? "stream" : "isotp", lidar != nullptr ? "vlp16:" : "none",
               lidar != nullptr ? lidar_endpoint.c_str() : "",
               lidar == nullptr ? "" : lidar_cfg.mount == sensor::vlp16::Mount::kInverted ? " (inverted)" : " (upright)");

  TimeUs next_stats = start + static_cast<TimeUs>(stats_s) * 1000000u;
  while (g_stop == 0) {
    const TimeUs now = bus::monotonic_now_us();
    if (duration_s != 0 && now - start >= static_cast<TimeUs>(duration_s) * 1000000u) break;
    agent->step(now);
    Pose3f T_A_B;
    if (split.take_odometry(T_A_B)) agent->on_odometry(T_A_B, now);
    if (can_drive) agent->on_drive_stall(split.drive_stalled());  // the safety layer's stall check ORs it in
    ScanChunk chunk;
    for (int k = 0; lidar != nullptr && k < kMaxChunksPerTurn && lidar->next_chunk(chunk); ++k) {
      agent->on_scan_chunk(chunk.points, chunk.count, chunk.stamp_us);
      if (chunk.end_of_scan) agent->on_end_of_scan(chunk.stamp_us);
    }
    if (stats_s != 0 && now >= next_stats) {
      next_stats += static_cast<TimeUs>(stats_s) * 1000000u;
      const AgentCounters& c = agent->counters();
      const TaskStats& ctl = agent->task_stats(TaskId::kControl);
      std::fprintf(stderr,
                   "muitare-agent: state=%s rx=%u tx=%u heartbeats=%u paths=%u rejected=%u keyframes=%u/%u "
                   "watchdog=%u control p99=%u ns max=%u ns\n",
                   to_string(agent->state()), c.link.frames_rx, c.link.frames_tx, c.link.heartbeats_sent,
                   c.follower.paths_accepted,
                   c.follower.paths_rejected_malformed + c.follower.paths_rejected_stale +
                       c.follower.paths_rejected_session + c.follower.paths_rejected_not_running,
                   c.keyframe.sent, c.keyframe.made, c.follower.watchdog_stops, ctl.p99_ticks(), ctl.max_ticks);
      {
        char line[512];
        linux_agent::format_timing_line(*agent, linux_agent::process_cpu(), static_cast<double>(now - start) * 1e-6, line,
                                        sizeof line);
        std::fprintf(stderr, "%s\n", line);
      }
      if (can_drive) {
        const DriveOdometryCounters& o = split.odometry().counters();
        const Pose2f p = split.odometry().planar();
        std::fprintf(stderr,
                     "muitare-agent: drive odometry steps=%u tilted=%u planar=%u gaps=%u attitudes=%u "
                     "attitude_rejected=%u malformed=%u pose x=%.2f y=%.2f z=%.2f yaw=%.3f roll=%.3f pitch=%.3f\n",
                     o.odometry_steps, o.tilted_steps, o.planar_steps, o.odometry_gaps, o.attitudes,
                     o.attitude_rejected, split.drive_malformed(), static_cast<double>(p.x), static_cast<double>(p.y),
                     static_cast<double>(split.odometry().z()), static_cast<double>(p.yaw),
                     static_cast<double>(split.odometry().roll()), static_cast<double>(split.odometry().pitch()));
        const GyroHeading& h = split.odometry().heading();
        const GyroHeadingCounters& g = h.counters();
        std::fprintf(stderr,
                     "muitare-agent: heading wheel_steps=%u gyro_steps=%u gyro_implausible=%u no_gyro=%u "
                     "bias_samples=%u bias_refused=%u gyro_bias=%.5f rad/s%s\n",
                     g.wheel_steps, g.gyro_steps, g.gyro_implausible, g.no_gyro_steps, g.bias_samples, g.bias_refused,
                     static_cast<double>(h.bias_rps()), h.bias_known() ? "" : " (not yet learnt)");
      }
      if (lidar != nullptr) {
        const sensor::Vlp16Counters& l = lidar->counters();
        std::fprintf(stderr, "muitare-agent: lidar packets=%u ok=%u bad=%u dup=%u late=%u gaps=%u scans=%u points=%u\n",
                     lidar->socket_counters().datagrams, l.accepted, l.rejected(), l.duplicates, l.out_of_order, l.gaps,
                     l.scans, l.points);
      }
    }
    // Sleep until the next task is due or a lidar datagram comes. Not on the CAN socket: only the link task
    // reads it, on its period, so a frame waking the loop earlier made it spin until then (up to the 2 ms
    // link period per frame; measured in the VM, docs/hil.md "Session 8"). Frames wait in the socket's queue.
    const TimeUs due = agent->next_due();
    const TimeUs after = bus::monotonic_now_us();
    TimeUs wait_us = due > after ? due - after : 0;
    if (wait_us > kMaxSleepUs) wait_us = kMaxSleepUs;
    const timespec sleep{0, static_cast<long>(wait_us) * 1000L};
    pollfd fds[1] = {{lidar != nullptr ? lidar->poll_fd() : -1, POLLIN, 0}};
    (void)::ppoll(fds, 1, &sleep, nullptr);
  }
  drive_can.command(0.0f, 0.0f);  // leave the robot stopped
  if (lidar != nullptr) lidar->~Vlp16UdpSource();
  agent->~Agent();
  return 0;
}
