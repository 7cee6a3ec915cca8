// Builds a world by name: the procedural generators (seeded, scaled) and user meshes.
#pragma once

#include "sim/world/world.hpp"

#include <cstdint>
#include <string>

namespace muitare::sim {

// name: "rooms", "loop", "campus-patch", "campus", "garage", or "mesh:<file>".
// Throws ScenarioError (field "world") for unknown names, missing or degenerate meshes.
World make_world(const std::string& name, uint64_t seed, double size_scale);

// Each generator is a pure function of (seed, scale).
World make_rooms_world(uint64_t seed);
World make_loop_world(uint64_t seed);
World make_campus_world(uint64_t seed, double size_scale);  // full size 340 m x 340 m at scale 1
World make_garage_world(uint64_t seed, double size_scale);  // 5 floors, about 140 m x 130 m at scale 1
World load_mesh_world(const std::string& path);

// Shared by the generators: a closed outer wall around [x0,x1] x [y0,y1].
void add_boundary_walls(TriangleMesh& mesh, double x0, double y0, double x1, double y1, double z0,
                        double height, double thickness);

}  // namespace muitare::sim
