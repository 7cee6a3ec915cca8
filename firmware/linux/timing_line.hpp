// muitare-agent's timing line (docs/hil.md, "Session 8"): where the process's time goes. Each task's and the
// lidar ingest's summed wall time (their TickSource is CLOCK_MONOTONIC, so preemption counts in), p99, max
// and periods skipped, against the process's CPU time since start; the rest is the loop (poll, the lidar
// socket and packet decoding, the bus port). tools/vcan-vm/hil reads it back (keys kept as they are).
#pragma once

#include <cstddef>

#include "firmware/core/agent.hpp"

namespace muitare::firmware::linux_agent {

// The process's CPU time, seconds (getrusage(RUSAGE_SELF)).
struct ProcessCpu {
  double user_s = 0.0;
  double system_s = 0.0;
};
ProcessCpu process_cpu();

// "muitare-agent: timing link=COUNT/TOTALms/p99=Pus/max=Mus/late=L control=... keyframe=... safety=...
// ingest=... cpu=Cs (user U) wall=Ws", no newline, into out (always terminated, cut at size). Returns the
// length it wanted, as snprintf. Ticks are nanoseconds (muitare-agent's SteadyTicks).
int format_timing_line(const Agent& agent, const ProcessCpu& cpu, double wall_s, char* out, size_t size);

}  // namespace muitare::firmware::linux_agent
