#include "sim/scenario_config.hpp"
#include "sim/world/world_factory.hpp"
namespace muitare::sim {
World make_campus_world(uint64_t, double) { throw ScenarioError("scenario field 'world': campus not built yet"); }
}  // namespace muitare::sim
