// bench-merge: speed of the merge pipeline's pieces and the accuracy of registration and merging.
// Prints "BENCH merge.<name> <value> <unit>"; MUITARE_BENCH_ONLY (a name prefix) selects lines.
// Usage: bench-merge [--data DIR]   (DIR holds lidar-pair/; default $MUITARE_REFERENCE_DATA)
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <algorithm>

#include "server/merge/ring_key_index.hpp"
#include "server/merge/scan_context.hpp"
#include "server/registration/cloud_file.hpp"
#include "server/registration/icp.hpp"
#include "tests/server/merge/scenario.hpp"

namespace {

// Timings are this thread's CPU time: the machine is shared, so wall time measures the neighbours too.
struct Clock {
  using time_point = double;
  static double now() {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
  }
};
std::string g_only;

bool wanted(const std::string& name) {
  const std::string full = "merge." + name;
  return g_only.empty() || full.rfind(g_only, 0) == 0 || g_only.rfind(full, 0) == 0;
}
void emit(const std::string& name, double value, const char* unit) {
  if (wanted(name)) std::printf("BENCH merge.%s %.6g %s\n", name.c_str(), value, unit);
}
double ms_since(double t0) { return Clock::now() - t0; }

muitare::test::World garage() { return muitare::test::overlap_scenario().world; }

}  // namespace

int main(int argc, char** argv) {
  using namespace muitare;
  using namespace muitare::server::merge;
  if (const char* o = std::getenv("MUITARE_BENCH_ONLY")) g_only = o;
  std::string data_dir = std::getenv("MUITARE_REFERENCE_DATA") ? std::getenv("MUITARE_REFERENCE_DATA") : "";
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::strcmp(argv[i], "--data") == 0) data_dir = argv[i + 1];
  }

  const auto world = garage();
  test::Lidar lidar;
  std::mt19937 rng(1);
  ScanContextConfig sc_cfg;

  // Scans along the garage lanes.
  std::vector<std::vector<Eigen::Vector3f>> scans;
  if (wanted("descriptor") || wanted("retrieval") || wanted("icp")) {
    for (int i = 0; i < 40; ++i) scans.push_back(test::scan(world, test::planar(3 + 0.85 * i, 5, 0.05 * i, 0.5), lidar, rng));
  }

  if (wanted("descriptor")) {
    const auto t0 = Clock::now();
    size_t points = 0;
    int reps = 0;
    for (int r = 0; r < 5; ++r) {
      for (const auto& s : scans) {
        const auto sc = make_scan_context(s, sc_cfg);
        points += s.size() + (sc.empty() ? 1 : 0);
        ++reps;
      }
    }
    emit("descriptor_ms", ms_since(t0) / reps, "ms");
    emit("descriptor_points", static_cast<double>(points) / reps, "points");
  }

  if (wanted("retrieval")) {
    // 10,000 stored descriptors: the 40 real scans, each perturbed (noise on every cell) 250 times.
    std::vector<ScanContext> stored;
    RingKeyIndex index(sc_cfg.rings);
    std::normal_distribution<float> noise(0.0f, 0.15f);
    std::vector<ScanContext> base;
    for (const auto& s : scans) base.push_back(make_scan_context(s, sc_cfg));
    for (int k = 0; k < 10000; ++k) {
      ScanContext sc = base[static_cast<size_t>(k) % base.size()];
      for (auto& c : sc.cells) {
        if (c > 0) c = std::max(0.0f, c + noise(rng));
      }
      for (int r = 0; r < sc.rings; ++r) {
        double sum = 0;
        for (int s = 0; s < sc.sectors; ++s) sum += sc.cells[static_cast<size_t>(r * sc.sectors + s)];
        sc.ring_key[static_cast<size_t>(r)] = static_cast<float>(sum / sc.sectors);
      }
      index.add(sc.ring_key);
      stored.push_back(std::move(sc));
    }
    const auto t0 = Clock::now();
    int hits = 0;
    const int queries = 200;
    for (int q = 0; q < queries; ++q) {
      const auto& query = base[static_cast<size_t>(q) % base.size()];
      double best = 2;
      size_t best_j = 0;
      for (const auto& [j, d2] : index.nearest(query.ring_key, 5)) {
        const auto m = compare(query, stored[j]);
        if (m.distance < best) {
          best = m.distance;
          best_j = j;
        }
      }
      if (best_j % base.size() == static_cast<size_t>(q) % base.size()) ++hits;
    }
    emit("retrieval_ms_10k", ms_since(t0) / queries, "ms");
    emit("retrieval_top1_10k", static_cast<double>(hits) / queries, "ratio");
  }

  if (wanted("icp")) {
    // Two 5,000-point scans 0.8 m and 3 degrees apart; time includes the target's k-d tree and normals.
    test::Lidar dense = lidar;
    dense.voxel_m = 0.1;
    auto a = test::scan(world, test::planar(3 + 0.85 * 10, 5, 0.5, 0.5), dense, rng);
    auto b = test::scan(world, test::planar(3 + 0.85 * 11, 5, 0.55, 0.5), dense, rng);
    a.resize(std::min<size_t>(a.size(), 5000));
    b.resize(std::min<size_t>(b.size(), 5000));
    server::registration::IcpConfig cfg;
    double total = 0;
    int reps = 5;
    server::registration::IcpResult r;
    for (int i = 0; i < reps; ++i) {
      const auto t0 = Clock::now();
      r = server::registration::align_point_to_plane(b, a, Eigen::Isometry3d::Identity(), cfg);
      total += ms_since(t0);
    }
    const Eigen::Isometry3d truth = test::planar(3 + 0.85 * 10, 5, 0.5, 0.5).inverse() * test::planar(3 + 0.85 * 11, 5, 0.55, 0.5);
    emit("icp_ms_5k", total / reps, "ms");
    emit("icp_points", static_cast<double>(a.size()), "points");
    emit("icp_iterations", r.iterations, "count");
    emit("icp_5k_translation_error_m", (r.T_target_source.translation() - truth.translation()).norm(), "m");
  }

  if (wanted("real_pair")) {
    const std::filesystem::path dir = std::filesystem::path(data_dir) / "lidar-pair";
    if (data_dir.empty() || !std::filesystem::exists(dir / "source.ply")) {
      std::fprintf(stderr, "bench-merge: real pair not found (set MUITARE_REFERENCE_DATA or --data): skipped\n");
    } else {
      const auto src = server::registration::read_cloud_file((dir / "source.ply").string());
      const auto tgt = server::registration::read_cloud_file((dir / "target.ply").string());
      Eigen::Matrix4d ref;
      std::ifstream f(dir / "T_target_source.txt");
      for (int i = 0; i < 16; ++i) f >> ref(i / 4, i % 4);
      const Eigen::Isometry3d T_ref(ref);
      const auto t0 = Clock::now();
      const auto r = server::registration::align_coarse_to_fine(src.points, tgt.points, Eigen::Isometry3d::Identity(),
                                                        server::registration::coarse_to_fine_stages(0.1), server::registration::IcpConfig{});
      const double ms = ms_since(t0);
      const Eigen::Isometry3d D = T_ref.inverse() * r.T_target_source;
      emit("real_pair_translation_error_m", D.translation().norm(), "m");
      emit("real_pair_rotation_error_deg", Eigen::AngleAxisd(D.linear()).angle() * 180.0 / std::numbers::pi, "deg");
      emit("real_pair_ms", ms, "ms");
      emit("real_pair_inlier_ratio", r.inlier_ratio, "ratio");
    }
  }

  // Place recognition on the synthetic garage: agent 2's keyframes queried against agent 1's (open loop,
  // the overlap scenario's routes). A query is a true match when the retrieved keyframe is within 3 m.
  if (wanted("pr.")) {
    auto sc = test::overlap_scenario();
    std::vector<std::vector<ScanContext>> desc(2);
    std::vector<std::vector<Eigen::Vector3d>> pos_W(2);
    std::vector<RingKeyIndex> index;
    index.emplace_back(sc_cfg.rings);
    for (size_t k = 0; k < 2; ++k) {
      auto& a = sc.agents[k];
      a.pos_W = a.T_W_A.translation().head<2>();
      a.yaw_W = std::atan2(a.T_W_A.linear()(1, 0), a.T_W_A.linear()(0, 0));
      for (int step = 0; step < 400 && a.route_next < a.route_W.size(); ++step) {
        a.step(0.5, nullptr);
        if (!a.keyframe_due()) continue;
        const auto kf = a.make_keyframe(sc.world, sc.lidar, step * 0.5, rng);
        desc[k].push_back(make_scan_context(kf.points_S, sc_cfg));
        pos_W[k].push_back((a.T_W_A * kf.T_A_S).translation());
        if (k == 0) index[0].add(desc[0].back().ring_key);
      }
    }
    struct Q {
      double d;
      bool correct;
    };
    std::vector<Q> qs;
    int positives = 0;
    for (size_t i = 0; i < desc[1].size(); ++i) {
      bool has_true = false;
      for (const auto& p : pos_W[0]) has_true = has_true || (p - pos_W[1][i]).norm() < 3.0;
      positives += has_true ? 1 : 0;
      double best = 2;
      size_t best_j = 0;
      for (const auto& [j, d2] : index[0].nearest(desc[1][i].ring_key, 5)) {
        const auto m = compare(desc[1][i], desc[0][j]);
        if (m.distance < best) {
          best = m.distance;
          best_j = j;
        }
      }
      qs.push_back({best, (pos_W[0][best_j] - pos_W[1][i]).norm() < 3.0});
    }
    std::sort(qs.begin(), qs.end(), [](const Q& a, const Q& b) { return a.d < b.d; });
    int tp = 0, fp = 0;
    double recall_at_full_precision = 0;
    for (const auto& q : qs) {
      (q.correct ? tp : fp) += 1;
      if (fp == 0 && positives > 0) recall_at_full_precision = static_cast<double>(tp) / positives;
    }
    int tp_t = 0, fp_t = 0;
    for (const auto& q : qs) {
      if (q.d < MergeConfig{}.match_distance) (q.correct ? tp_t : fp_t) += 1;
    }
    emit("pr.garage.queries", static_cast<double>(qs.size()), "count");
    emit("pr.garage.positives", positives, "count");
    emit("pr.garage.recall_at_100_precision", recall_at_full_precision, "ratio");
    emit("pr.garage.precision_at_match_distance", tp_t + fp_t > 0 ? static_cast<double>(tp_t) / (tp_t + fp_t) : 1.0, "ratio");
    emit("pr.garage.recall_at_match_distance", positives > 0 ? static_cast<double>(tp_t) / positives : 0.0, "ratio");
  }

  // Closed-loop merging in the synthetic worlds, per strategy.
  for (const auto strategy : {MergeStrategy::kMuiTare, MergeStrategy::kSmmr, MergeStrategy::kTrust}) {
    const std::string sname = strategy == MergeStrategy::kMuiTare ? "muitare" : to_string(strategy);
    for (const char* scene : {"overlap", "aliased"}) {
      const std::string prefix = std::string(scene) + "." + sname + ".";
      if (!wanted(prefix)) continue;
      MergeConfig cfg;
      cfg.strategy = strategy;
      const auto r = test::run(std::strcmp(scene, "overlap") == 0 ? test::overlap_scenario() : test::aliased_scenario(), cfg);
      double verify_m = 0, verify_s = 0;
      for (const auto& c : r.candidates) {
        verify_m += c.verify_distance_m;
        verify_s += c.verify_time_s;
      }
      emit(prefix + "merges", static_cast<double>(r.stats.merges), "count");
      emit(prefix + "wrong_merges", r.wrong_merges, "count");
      emit(prefix + "verify_distance_m", verify_m, "m");
      emit(prefix + "verify_time_s", verify_s, "s");
      if (std::strcmp(scene, "overlap") == 0) {
        emit(prefix + "merge_translation_error_m", r.worst_merge_translation_error_m, "m");
        emit(prefix + "merge_rotation_error_deg", r.worst_merge_rotation_error_deg, "deg");
      }
    }
  }
  return 0;
}
