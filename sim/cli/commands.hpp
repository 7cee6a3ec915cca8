// muitare-sim subcommands, one file each; main.cpp dispatches. Each returns the process exit code
// (0 ok, 1 failure, 2 usage) and takes argv with argv[0] = the subcommand name. The lead adds
// run_command (sim/runner/) and hil_command here.
#pragma once

namespace muitare::sim::cli {

int world_command(int argc, char** argv);
int drive_command(int argc, char** argv);
int run_command(int argc, char** argv);  // sim/runner/run_command.cpp

}  // namespace muitare::sim::cli
