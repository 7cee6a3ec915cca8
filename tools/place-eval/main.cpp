// muitare-place-eval: place recognition on simulated trajectories with revisits, per world.
//
//   muitare-place-eval [--worlds rooms,loop,campus-patch,garage,campus] [--seed S] [--seconds T] [--out DIR]
//
// One robot per world wanders for T simulated seconds (the simulator's WanderDriver), then drives its own
// path back (pure pursuit on its odometry), so every place is revisited at least once, the other way
// round. A keyframe every 2 m (one lidar revolution, 0.2 m voxels, sensor frame, as the firmware sends).
// Each keyframe queries the ones stored before it (all but the last 30 m of path, which are its own
// neighbours) exactly as the merge engine does: 5 ring-key neighbours re-ranked by the Scan Context
// distance. The answer is correct when it lies within 3 m of the query (true positions, 3-D: another
// floor is another place). Two scores are compared: the plain Scan Context distance, and the same
// gated by the engine's uniqueness test (an answer whose best alternative farther than 10 m is not at
// least 0.05 worse is refused). Prints BENCH lines (precision-recall summary) and writes DIR/pr.csv and
// DIR/place_recognition_pr.png (gnuplot). Deterministic for a seed.
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <memory>
#include <stdexcept>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "server/merge/merge_config.hpp"
#include "server/merge/precision_recall.hpp"
#include "server/merge/ring_key_index.hpp"
#include "server/merge/scan_context.hpp"
#include "server/registration/voxel_downsample.hpp"
#include "server/report/gnuplot.hpp"
#include "sim/drivers/test_drivers.hpp"
#include "sim/simulation.hpp"

namespace {

using namespace muitare;
using server::merge::PlaceQuery;

struct Keyframe {
  Eigen::Vector3d p_A;  // odometry position (what the server knows)
  Eigen::Vector3d p_W;  // true position (ground truth, for scoring only)
  server::merge::ScanContext sc;
};

struct WorldResult {
  std::string world;
  int keyframes = 0;
  double path_m = 0;
  server::merge::PrCurve plain, gated;
};

constexpr double kKeyframeSpacingM = 2.0;
constexpr double kCorrectRadiusM = 3.0;
constexpr double kExcludedPathM = 30.0;

std::vector<Keyframe> drive_and_record(const std::string& world, uint64_t seed, double seconds, double* path_m) {
  sim::ScenarioConfig cfg;
  cfg.world = world;
  cfg.robots = 1;
  cfg.seed = seed;
  sim::Simulation s(cfg);
  const Eigen::Isometry3d T_base_sensor = s.T_base_sensor_iso();
  sim::WanderDriver wander(seed * 131 + 7);
  std::vector<muitare::LidarPoint> partial;
  std::vector<Keyframe> out;
  std::vector<Eigen::Vector2d> trail_A;  // odometry positions every metre, for the way back
  Eigen::Vector3d last_kf_A(1e9, 0, 0);
  double travelled = 0;
  Eigen::Vector3d prev_A = s.odometry_T_Ai_base(0).translation();
  std::unique_ptr<sim::WaypointDriver> back;
  const long steps = std::lround(2 * seconds / cfg.physics_dt_s);
  for (long k = 0; k < steps; ++k) {
    std::vector<muitare::LidarPoint> full;
    bool have_full = false;
    for (auto& c : s.take_lidar(0)) {
      partial.insert(partial.end(), c.points.begin(), c.points.end());
      if (c.ends_scan) {
        full.swap(partial);
        partial.clear();
        have_full = true;
      }
    }
    const Eigen::Isometry3d T_A_base = s.odometry_T_Ai_base(0);
    const Eigen::Vector3d p_A = T_A_base.translation();
    travelled += (p_A - prev_A).norm();
    prev_A = p_A;
    if (trail_A.empty() || (trail_A.back() - p_A.head<2>()).norm() >= 1.0) trail_A.push_back(p_A.head<2>());
    if (have_full && (p_A - last_kf_A).norm() >= kKeyframeSpacingM) {
      std::vector<Eigen::Vector3f> pts;
      pts.reserve(full.size());
      for (const auto& q : full) pts.emplace_back(q.x, q.y, q.z);
      Keyframe kf;
      kf.p_A = (T_A_base * T_base_sensor).translation();
      kf.p_W = (s.T_W_base(0) * T_base_sensor).translation();
      kf.sc = server::merge::make_scan_context(server::registration::voxel_downsample(pts, 0.2), {});
      out.push_back(std::move(kf));
      last_kf_A = p_A;
    }
    sim::VelocityCommand cmd;
    if (s.sim_time() < seconds) {
      cmd = wander.update(full, cfg.physics_dt_s);
    } else {
      if (!back) back = std::make_unique<sim::WaypointDriver>(std::vector<Eigen::Vector2d>(trail_A.rbegin(), trail_A.rend()), 1.5);
      if (back->done()) break;
      const Eigen::Vector3d x = T_A_base.linear() * Eigen::Vector3d::UnitX();
      cmd = back->update(p_A.head<2>(), std::atan2(x.y(), x.x()));
    }
    s.set_velocity_command(0, cmd.forward_mps, cmd.yaw_rate_rps);
    s.step();
  }
  *path_m = travelled;
  return out;
}

WorldResult evaluate(const std::string& world, const std::vector<Keyframe>& kfs, double path_m) {
  const server::merge::MergeConfig mc;  // the engine's defaults: retrieval and the uniqueness test
  WorldResult r;
  r.world = world;
  r.keyframes = static_cast<int>(kfs.size());
  r.path_m = path_m;
  const size_t excluded = static_cast<size_t>(kExcludedPathM / kKeyframeSpacingM);
  server::merge::RingKeyIndex index(mc.descriptor.rings);
  std::vector<PlaceQuery> plain, gated;
  for (size_t q = 0; q < kfs.size(); ++q) {
    while (index.size() + excluded < q) index.add(kfs[index.size()].sc.ring_key);
    if (index.size() == 0) continue;
    PlaceQuery a;
    for (size_t j = 0; j < index.size(); ++j) {
      if ((kfs[j].p_W - kfs[q].p_W).norm() <= kCorrectRadiusM) a.revisit = true;
    }
    double best = 2;
    size_t best_j = 0;
    for (const auto& [j, d2] : index.nearest(kfs[q].sc.ring_key, static_cast<size_t>(mc.retrieval_candidates))) {
      const double d = server::merge::compare(kfs[q].sc, kfs[j].sc).distance;
      if (d < best) {
        best = d;
        best_j = j;
      }
    }
    a.score = best;
    a.correct = (kfs[best_j].p_W - kfs[q].p_W).norm() <= kCorrectRadiusM;
    plain.push_back(a);
    // The uniqueness test of the merge engine (odometry positions, as the engine has them).
    double alt = 1.0;
    for (const auto& [j, d2] : index.nearest(kfs[q].sc.ring_key, static_cast<size_t>(mc.ambiguity_candidates))) {
      if ((kfs[j].p_A - kfs[best_j].p_A).norm() <= mc.ambiguity_radius_m) continue;
      alt = std::min(alt, server::merge::compare(kfs[q].sc, kfs[j].sc).distance);
    }
    PlaceQuery g = a;
    if (alt - best < mc.ambiguity_margin) g.score = std::numeric_limits<double>::infinity();
    gated.push_back(g);
  }
  r.plain = server::merge::precision_recall(plain);
  r.gated = server::merge::precision_recall(gated);
  return r;
}

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

// Precision / recall at the engine's match_distance (the operating point).
const server::merge::PrPoint* at_threshold(const server::merge::PrCurve& c, double thr) {
  const server::merge::PrPoint* best = nullptr;
  for (const auto& p : c.points) {
    if (p.threshold < thr) best = &p;
  }
  return best;
}

int usage() {
  std::fprintf(stderr,
               "usage: muitare-place-eval [--worlds a,b,...] [--seed S] [--seconds T] [--out DIR]\n"
               "  worlds: rooms, loop, campus-patch, garage, campus (default: all five)\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> worlds = {"rooms", "loop", "campus-patch", "garage", "campus"};
  uint64_t seed = 1;
  double seconds = 240;
  std::string out = "out/place-eval";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (i + 1 >= argc) return usage();
    const std::string v = argv[++i];
    char* end = nullptr;
    if (a == "--worlds") {
      worlds = split(v);
    } else if (a == "--seed") {
      seed = std::strtoull(v.c_str(), &end, 10);
      if (*end != '\0') return usage();
    } else if (a == "--seconds") {
      seconds = std::strtod(v.c_str(), &end);
      if (*end != '\0' || !(seconds > 0 && seconds < 36000)) return usage();
    } else if (a == "--out") {
      out = v;
    } else {
      return usage();
    }
  }
  if (worlds.empty()) return usage();
  std::filesystem::create_directories(out);
  const double thr = server::merge::MergeConfig{}.match_distance;
  std::vector<WorldResult> results;
  std::ofstream csv(out + "/pr.csv");
  csv << "world,score,threshold,precision,recall\n";
  for (const auto& w : worlds) {
    double path_m = 0;
    std::vector<Keyframe> kfs;
    try {
      kfs = drive_and_record(w, seed, seconds, &path_m);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "muitare-place-eval: world '%s': %s\n", w.c_str(), e.what());
      return 2;
    }
    results.push_back(evaluate(w, kfs, path_m));
    const auto& r = results.back();
    for (const auto* c : {&r.plain, &r.gated}) {
      for (const auto& p : c->points) {
        csv << w << ',' << (c == &r.plain ? "scan-context" : "unique") << ',' << p.threshold << ',' << p.precision << ','
            << p.recall << '\n';
      }
    }
    const std::string n = "place." + w;
    std::printf("BENCH %s.keyframes %d count\n", n.c_str(), r.keyframes);
    std::printf("BENCH %s.revisit_queries %d count\n", n.c_str(), r.plain.revisits);
    std::printf("BENCH %s.recall_at_precision_1 %.3f ratio\n", n.c_str(), r.plain.recall_at_full_precision);
    std::printf("BENCH %s.max_f1 %.3f ratio\n", n.c_str(), r.plain.max_f1);
    if (const auto* p = at_threshold(r.plain, thr)) {
      std::printf("BENCH %s.precision_at_match_distance %.3f ratio\n", n.c_str(), p->precision);
      std::printf("BENCH %s.recall_at_match_distance %.3f ratio\n", n.c_str(), p->recall);
    }
    std::printf("BENCH %s.unique.recall_at_precision_1 %.3f ratio\n", n.c_str(), r.gated.recall_at_full_precision);
    if (const auto* p = at_threshold(r.gated, thr)) {
      std::printf("BENCH %s.unique.precision_at_match_distance %.3f ratio\n", n.c_str(), p->precision);
      std::printf("BENCH %s.unique.recall_at_match_distance %.3f ratio\n", n.c_str(), p->recall);
    }
    std::fflush(stdout);
  }
  csv.close();
  // One panel per world: both scores' curves.
  std::ostringstream gp;
  const int n = static_cast<int>(results.size());
  gp << "set terminal pngcairo size " << 360 * n << ",380 font ',9'\n"
     << "set output " << server::gnuplot_quote(out + "/place_recognition_pr.png") << "\n"
     << "set datafile separator ','\nset multiplot layout 1," << n << "\n"
     << "set xrange [0:1]\nset yrange [0:1.02]\nset xlabel 'recall'\nset ylabel 'precision'\nset key bottom left\n";
  for (const auto& r : results) {
    gp << "set title '" << r.world << " (" << r.keyframes << " keyframes, " << static_cast<int>(r.path_m) << " m)'\n"
       << "plot " << server::gnuplot_quote(out + "/pr.csv") << " using (stringcolumn(1) eq '" << r.world
       << "' && stringcolumn(2) eq 'scan-context' ? $5 : 1/0):4 with lines lw 2 title 'Scan Context', "
       << "'' using (stringcolumn(1) eq '" << r.world
       << "' && stringcolumn(2) eq 'unique' ? $5 : 1/0):4 with lines lw 2 dt 2 title '+ uniqueness test'\n";
  }
  gp << "unset multiplot\n";
  const std::string err = server::run_gnuplot(gp.str());
  if (!err.empty()) std::fprintf(stderr, "muitare-place-eval: plot not written: %s\n", err.c_str());
  else std::printf("wrote %s/place_recognition_pr.png and %s/pr.csv\n", out.c_str(), out.c_str());
  return 0;
}
