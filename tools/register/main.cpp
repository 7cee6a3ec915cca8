// muitare-register SOURCE TARGET [--out ALIGNED] [--voxel M (final voxel, default 0.1)] [--max-iterations N]
// Registers SOURCE onto TARGET (PLY or PCD) from the identity with coarse-to-fine point-to-plane ICP and
// prints one JSON object: T_target_source (4x4 row-major, metres), converged, iterations, fitness,
// inlier_ratio, ms. --out writes SOURCE transformed into TARGET's frame (binary PLY).
// Exit status: 0 converged, 1 not converged, 2 usage or unreadable input (reason on stderr).
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "server/registration/cloud_file.hpp"
#include "server/registration/icp.hpp"

namespace {
int usage() {
  std::fprintf(stderr, "usage: muitare-register SOURCE TARGET [--out ALIGNED.ply] [--voxel M] [--max-iterations N]\n");
  return 2;
}
}  // namespace

int main(int argc, char** argv) {
  using namespace muitare::server::registration;
  std::string source_path, target_path, out_path;
  double voxel = 0.1;
  IcpConfig cfg;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--out" && i + 1 < argc) {
      out_path = argv[++i];
    } else if (a == "--voxel" && i + 1 < argc) {
      voxel = std::strtod(argv[++i], nullptr);
      if (!(voxel > 0.01 && voxel < 100)) return usage();
    } else if (a == "--max-iterations" && i + 1 < argc) {
      cfg.max_iterations = std::atoi(argv[++i]);
      if (cfg.max_iterations <= 0) return usage();
    } else if (a.rfind("--", 0) == 0) {
      return usage();
    } else if (source_path.empty()) {
      source_path = a;
    } else if (target_path.empty()) {
      target_path = a;
    } else {
      return usage();
    }
  }
  if (source_path.empty() || target_path.empty()) return usage();
  const auto source = read_cloud_file(source_path);
  if (!source.ok()) {
    std::fprintf(stderr, "muitare-register: %s\n", source.error.c_str());
    return 2;
  }
  const auto target = read_cloud_file(target_path);
  if (!target.ok()) {
    std::fprintf(stderr, "muitare-register: %s\n", target.error.c_str());
    return 2;
  }
  const std::vector<IcpStage> stages = coarse_to_fine_stages(voxel);
  const auto t0 = std::chrono::steady_clock::now();
  const IcpResult r = align_coarse_to_fine(source.points, target.points, Eigen::Isometry3d::Identity(), stages, cfg);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::printf("{\"T_target_source\": [");
  const Eigen::Matrix4d M = r.T_target_source.matrix();
  for (int i = 0; i < 16; ++i) std::printf("%s%.9g", i ? ", " : "", M(i / 4, i % 4));
  std::printf("], \"converged\": %s, \"iterations\": %d, \"fitness\": %.6g, \"inlier_ratio\": %.6g, \"ms\": %.3f}\n",
              r.converged ? "true" : "false", r.iterations, r.fitness, r.inlier_ratio, ms);
  if (!out_path.empty()) {
    std::vector<Eigen::Vector3f> aligned;
    aligned.reserve(source.points.size());
    for (const auto& p : source.points) {
      if (p.allFinite()) aligned.push_back((r.T_target_source * p.cast<double>()).cast<float>());
    }
    const std::string err = write_ply_xyz(out_path, aligned);
    if (!err.empty()) {
      std::fprintf(stderr, "muitare-register: %s\n", err.c_str());
      return 2;
    }
  }
  return r.converged ? 0 : 1;
}
