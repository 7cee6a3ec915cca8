#include "sim/world/world_factory.hpp"

#include "sim/scenario_config.hpp"

#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <assimp/Importer.hpp>
#include <filesystem>

namespace muitare::sim {
namespace {

void add_node(const aiScene* scene, const aiNode* node, const aiMatrix4x4& parent, TriangleMesh& out) {
  const aiMatrix4x4 T = parent * node->mTransformation;
  for (unsigned m = 0; m < node->mNumMeshes; ++m) {
    const aiMesh* mesh = scene->mMeshes[node->mMeshes[m]];
    const uint32_t base = static_cast<uint32_t>(out.vertices.size());
    for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
      const aiVector3D p = T * mesh->mVertices[v];
      out.add_vertex({p.x, p.y, p.z});
    }
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines after triangulation
      out.add_triangle(base + face.mIndices[0], base + face.mIndices[1], base + face.mIndices[2]);
    }
  }
  for (unsigned c = 0; c < node->mNumChildren; ++c) add_node(scene, node->mChildren[c], T, out);
}

}  // namespace

World load_mesh_world(const std::string& path) {
  if (!std::filesystem::is_regular_file(path))
    throw ScenarioError("scenario field 'world': mesh file '" + path + "' does not exist");
  Assimp::Importer importer;
  const aiScene* scene = importer.ReadFile(
      path, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices | aiProcess_FindDegenerates | aiProcess_SortByPType);
  if (!scene || !scene->mRootNode)
    throw ScenarioError("scenario field 'world': cannot read mesh '" + path + "': " + importer.GetErrorString());
  World w;
  w.name = "mesh:" + std::filesystem::path(path).filename().string();
  add_node(scene, scene->mRootNode, aiMatrix4x4(), w.mesh);
  if (w.mesh.triangles.empty()) throw ScenarioError("scenario field 'world': mesh '" + path + "' has no triangles");
  const size_t bad = w.mesh.count_degenerate();
  if (bad * 2 > w.mesh.triangles.size())
    throw ScenarioError("scenario field 'world': mesh '" + path + "' is degenerate (" + std::to_string(bad) + " of " +
                        std::to_string(w.mesh.triangles.size()) + " triangles have no area or bad vertices)");
  w.bounds = w.mesh.bounds();
  const Eigen::Vector3d size = w.bounds.size();
  if (!(size.x() > 1.0 && size.y() > 1.0))
    throw ScenarioError("scenario field 'world': mesh '" + path + "' spans less than 1 m in x or y (metres, z up expected)");
  w.bounds.max.z() += 2.0;  // room above the top surface for robots and rays
  w.floor_levels = {w.bounds.min.z()};
  return w;
}

World make_world(const std::string& name, uint64_t seed, double scale) {
  if (name == "rooms") return make_rooms_world(seed);
  if (name == "loop") return make_loop_world(seed);
  if (name == "campus") return make_campus_world(seed, scale);
  if (name == "campus-patch") {
    World w = make_campus_world(seed, 40.0 / 340.0);
    w.name = "campus-patch";
    return w;
  }
  if (name == "garage") return make_garage_world(seed, scale);
  if (name.rfind("mesh:", 0) == 0) return load_mesh_world(name.substr(5));
  throw ScenarioError("scenario field 'world': unknown world '" + name + "'");
}

}  // namespace muitare::sim
