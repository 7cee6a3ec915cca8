// muitare-sim subcommands, one file each; main.cpp dispatches. Each returns the process exit code
// (0 ok, 1 failure, 2 usage) and takes argv with argv[0] = the subcommand name. run_command lives
// in sim/runner/, hil_command in sim/cli/hil_command.cpp (its target is built by sim/hil/CMakeLists.txt).
#pragma once

namespace muitare::sim::cli {

int world_command(int argc, char** argv);
int drive_command(int argc, char** argv);
int run_command(int argc, char** argv);  // sim/runner/run_command.cpp
int hil_command(int argc, char** argv);  // sim/cli/hil_command.cpp (built with sim/hil/)

}  // namespace muitare::sim::cli
