// muitare-merge-truth WORLD [--agents N] [--seed S] [--scale F] [--placement random|far|near]
// Prints the true start pose (odometry origin T_W_Ai) of every robot of a simulation scenario, in the
// format of `muitare-sim hil --ground-truth` ({"world", "seed", "robots": [{"node", "start": {x, y, z, yaw}}]}),
// so that `muitare-merge LOG --truth FILE` can judge the merges of a `muitare-sim run ... --candump` log
// (the same world, agents, seed, scale and placement as the run; no reboots).
// Exit status: 0 done, 2 usage or a bad scenario.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <nlohmann/json.hpp>
#include <string>

#include "sim/simulation.hpp"

int main(int argc, char** argv) {
  using namespace muitare::sim;
  const char* usage = "usage: muitare-merge-truth WORLD [--agents N] [--seed S] [--scale F] [--placement random|far|near]\n";
  ScenarioConfig cfg;
  cfg.robots = 3;
  std::string world;
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      const bool has_value = i + 1 < argc;
      if (a == "--agents" && has_value) {
        cfg.robots = std::stoi(argv[++i]);
      } else if (a == "--seed" && has_value) {
        cfg.seed = std::stoull(argv[++i]);
      } else if (a == "--scale" && has_value) {
        cfg.size_scale = std::stod(argv[++i]);
      } else if (a == "--placement" && has_value) {
        cfg.start_placement = parse_start_placement(argv[++i], "--placement");
      } else if (world.empty() && a.rfind("--", 0) != 0) {
        world = a;
      } else {
        std::fputs(usage, stderr);
        return 2;
      }
    }
    if (world.empty()) {
      std::fputs(usage, stderr);
      return 2;
    }
    cfg.world = world;
    Simulation sim(cfg);
    nlohmann::json j;
    j["world"] = world;
    j["seed"] = cfg.seed;
    j["robots"] = nlohmann::json::array();
    for (int i = 0; i < sim.robot_count(); ++i) {
      const Eigen::Isometry3d T = sim.T_W_Ai(i);
      const Eigen::Vector3d x = T.linear() * Eigen::Vector3d::UnitX();
      j["robots"].push_back({{"node", i + 1},
                             {"start",
                              {{"x", T.translation().x()},
                               {"y", T.translation().y()},
                               {"z", T.translation().z()},
                               {"yaw", std::atan2(x.y(), x.x())}}}});
    }
    std::printf("%s\n", j.dump().c_str());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "muitare-merge-truth: %s\n", e.what());
    return 2;
  }
}
