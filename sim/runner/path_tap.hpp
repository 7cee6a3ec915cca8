// The agent's side of its CAN port in a simulation run, as a decorator: it watches the server's path
// messages on their way into the firmware (what the robot was told: the sequence number, "stop here")
// and can corrupt them, as payload bit errors that escaped the CAN CRC would.
//
// Why a decorator on the receiving port and not a bus fault: the question a run must answer is "did a
// robot act on a corrupt path?", so the tap has to know which messages it corrupted (their sequence
// numbers) and compare with what the firmware's follower accepted. Frames are followed through ISO-TP
// without reassembling (SF / FF / CF PCI and lengths only, ISO 15765-2 with the CAN FD escapes); a
// corruption XORs one message byte at offset >= 12 (after the path header, so the recorded sequence is
// the one a decoder would read; the CRC-32 detects every burst of up to 32 bits, so each corrupted
// message must be rejected). Deterministic for its seed.
#pragma once

#include <cstdint>
#include <set>

#include "shared/bus/mem/fault_model.hpp"
#include "shared/can/can_port.hpp"
#include "shared/protocol/ids.hpp"

namespace muitare::sim {

struct PathTapCounters {
  uint64_t messages_started = 0;  // ISO-TP messages from the server whose first (or single) frame arrived
  uint64_t frames_started = 0;    // ... and the frames they were sent in (from their lengths)
  uint64_t paths_seen = 0;        // complete path messages that reached the agent (its view)
  uint64_t frames_corrupted = 0;  // frames with a byte changed
  uint64_t paths_corrupted = 0;   // complete path messages that carried a changed byte
};

class PathTap final : public can::Port {
 public:
  // `inner` is the agent's own port; frames from `server` to `agent` are watched.
  PathTap(can::Port& inner, protocol::NodeId agent, protocol::NodeId server, double corrupt_probability,
          uint64_t seed);

  can::SendResult send(const can::Frame& frame, TimeUs deadline_us) override { return inner_.send(frame, deadline_us); }
  can::ReceiveResult receive(can::Frame& out, TimeUs* timestamp_us) override;
  const can::PortCounters& counters() const override { return inner_.counters(); }

  // The last complete path message the agent received (whether or not it decoded).
  bool has_path() const { return has_last_; }
  uint32_t last_sequence() const { return last_seq_; }
  bool last_was_stop() const { return last_stop_; }  // kPathFinal with no waypoints: "stop here", the agent is done
  TimeUs last_path_time_us() const { return last_time_us_; }
  // Whether the path with this sequence number reached the agent corrupted.
  bool corrupted(uint32_t sequence) const { return corrupted_seqs_.count(sequence) != 0; }
  // A rebooted firmware starts its sequence check afresh: forget what belonged to the old session.
  void forget_paths() { corrupted_seqs_.clear(); has_last_ = false; }
  const PathTapCounters& tap_counters() const { return counters_; }

 private:
  void on_frame(can::Frame& f, TimeUs stamp);
  void take_bytes(can::Frame& f, size_t from, size_t count);
  void complete(TimeUs stamp);
  void start(size_t total, size_t first_frame_bytes, size_t frame_bytes);

  can::Port& inner_;
  uint32_t watched_id_;
  double corrupt_probability_;
  bus::SplitMix64 rng_;
  // The message in flight (ISO-TP, one at a time per direction).
  bool active_ = false;
  size_t total_ = 0;
  size_t offset_ = 0;
  uint8_t header_[12] = {};
  bool corrupted_now_ = false;
  // What the agent was told last.
  bool has_last_ = false;
  uint32_t last_seq_ = 0;
  bool last_stop_ = false;
  TimeUs last_time_us_ = 0;
  std::set<uint32_t> corrupted_seqs_;
  PathTapCounters counters_;
};

}  // namespace muitare::sim
