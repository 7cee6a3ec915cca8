// muitare-sim: the simulator's command line. `muitare-sim <command> [args]`.
#include "sim/cli/commands.hpp"
#include "sim/cli/flags.hpp"
#include "sim/scenario_config.hpp"

#include <cstdio>
#include <cstring>
#include <exception>

namespace {

void usage() {
  std::fprintf(stderr,
               "usage: muitare-sim <command> [args]\n"
               "  world NAME [--seed S] [--scale F] [--out DIR]       write DIR/world.png and DIR/world.txt\n"
               "  drive NAME [--robots N] [--seed S] [--scale F] [--seconds T] [--driver wander|circle]\n"
               "             [--placement random|far|near] [--out DIR]  drive robots, write DIR/paths.png\n"
               "  run NAME [--strategy mui-tare|mtare|trust|smmr|tare] [--agents N] [--seed S] [--out DIR]\n"
               "             [--merge estimated|oracle] [--can fd|classic] [--time-cap S] [--bandwidth B/s]\n"
               "             [--loss P] [--duplicate P] [--reorder P] [--reboot ROBOT@S]... [--bus-off START:DUR]...\n"
               "             [--candump FILE|report] [--scale F] [--placement random|far|near] [--lidar-columns C]\n"
               "             [--corrupt-paths P] [--stuck-after S] [--completion-rule cells|targets] [--safety on|off]\n"
               "             [--keyframe-transport isotp|stream] [--name NAME] [--progress auto|off]\n"
               "             a full run: simulator, firmware and server over the in-process CAN bus\n"
               "  hil NAME --bus socketcan:IF|bus:NAME [--agents N] [--seed S] [--scale F] [--duration-s S]\n"
               "             [--lidar-port-base P] [--lidar-columns C] [--ground-truth FILE] [--picture PNG]\n"
               "             [--placement random|far|near] [--progress auto|off]\n"
               "             real time: drive controller CAN nodes 0x40+k and VLP-16 UDP to 127.0.0.1:P+k-1\n"
               "NAME: rooms, loop, campus-patch, campus, garage, mesh:<file>\n");
}

}  // namespace

int main(int argc, char** argv) {
  using namespace muitare::sim;
  if (argc < 2 || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h")) {
    usage();
    return argc < 2 ? 2 : 0;
  }
  try {
    if (!std::strcmp(argv[1], "world")) return cli::world_command(argc - 1, argv + 1);
    if (!std::strcmp(argv[1], "drive")) return cli::drive_command(argc - 1, argv + 1);
    if (!std::strcmp(argv[1], "run")) return cli::run_command(argc - 1, argv + 1);
    if (!std::strcmp(argv[1], "hil")) return cli::hil_command(argc - 1, argv + 1);
    std::fprintf(stderr, "muitare-sim: unknown command '%s'\n", argv[1]);
    usage();
    return 2;
  } catch (const cli::UsageError& e) {
    std::fprintf(stderr, "muitare-sim %s: %s\n", argv[1], e.what());
    return 2;
  } catch (const ScenarioError& e) {
    std::fprintf(stderr, "muitare-sim %s: %s\n", argv[1], e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "muitare-sim %s: error: %s\n", argv[1], e.what());
    return 1;
  }
}
