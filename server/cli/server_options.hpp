// The command line of the muitare-server process (see main.cpp), parsed into a value. Pure: no I/O.
#pragma once

#include <optional>
#include <string>

#include "server/app/strategy.hpp"

namespace muitare::server::cli {

struct ServerProcessOptions {
  std::string bus;                   // socketcan:IF or bus:NAME
  Strategy strategy = Strategy::kMuiTare;
  std::string out_dir = "runs";
  std::string name;                  // report folder name; empty: hil-<strategy>-<UTC time>
  double duration_s = 0;             // 0: until SIGINT/SIGTERM
  std::string ground_truth;          // muitare-sim hil's ground-truth file, read at shutdown
  enum class Progress { kAuto, kOff } progress = Progress::kAuto;
  double wait_bus_s = 30;            // keep trying to open the bus this long at start
  bool classic_can = false;          // ISO-TP with 8-byte frames (a classic CAN bus)
  uint32_t nominal_bps = 1000000;    // bit rates for the bus-load figure (the server cannot measure them)
  uint32_t data_bps = 5000000;
  uint64_t seed = 1;                 // the planner's randomized steps
  double ground_truth_wait_s = 5;    // wait this long for the ground-truth file to appear at shutdown
};

struct ParseOutcome {
  std::optional<ServerProcessOptions> options;  // empty on error or --help
  std::string error;                            // empty with --help
};

ParseOutcome parse_server_options(int argc, const char* const* argv);

const char* server_usage();

}  // namespace muitare::server::cli
