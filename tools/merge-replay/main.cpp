// muitare-merge LOG [--strategy mui-tare|smmr|trust]
// Replays a candump log of keyframe traffic through the merge engine offline and prints one JSON object:
// the sub-maps formed (members and T_M_A, 4x4 row-major), the merge events and the counters.
// Exit status: 0 done, 2 usage or unreadable log.
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "tools/merge-replay/replay.hpp"

int main(int argc, char** argv) {
  using namespace muitare;
  using namespace muitare::server::merge;
  std::string path;
  MergeConfig cfg;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--strategy" && i + 1 < argc) {
      if (!parse_strategy(argv[++i], &cfg.strategy)) {
        std::fprintf(stderr, "muitare-merge: unknown strategy '%s' (mui-tare, smmr, trust)\n", argv[i]);
        return 2;
      }
    } else if (path.empty() && a.rfind("--", 0) != 0) {
      path = a;
    } else {
      std::fprintf(stderr, "usage: muitare-merge LOG [--strategy mui-tare|smmr|trust]\n");
      return 2;
    }
  }
  if (path.empty()) {
    std::fprintf(stderr, "usage: muitare-merge LOG [--strategy mui-tare|smmr|trust]\n");
    return 2;
  }
  std::ifstream in(path);
  if (!in) {
    std::fprintf(stderr, "muitare-merge: cannot open '%s'\n", path.c_str());
    return 2;
  }
  const auto r = tools::replay_log(in, cfg);
  nlohmann::json j;
  j["strategy"] = to_string(cfg.strategy);
  j["lines"] = r.lines;
  j["bad_lines"] = r.bad_lines;
  j["frames"] = r.frames;
  j["keyframes"] = r.keyframes;
  j["keyframes_partial"] = r.keyframes_partial;
  j["keyframes_accepted"] = r.stats.keyframes_accepted;
  j["candidates"] = r.stats.candidates;
  j["merges"] = r.stats.merges;
  j["rejections"] = r.stats.rejections;
  auto seg = [](const server::SegmentId& s) { return nlohmann::json{{"agent", s.agent}, {"session", s.session}}; };
  auto mat = [](const Eigen::Isometry3d& T) {
    std::vector<double> v;
    for (int i = 0; i < 16; ++i) v.push_back(T.matrix()(i / 4, i % 4));
    return v;
  };
  j["submaps"] = nlohmann::json::array();
  for (const auto& m : r.submaps) {
    nlohmann::json jm{{"id", m.id}, {"anchor", seg(m.anchor)}, {"members", nlohmann::json::array()}};
    for (const auto& mem : m.members) {
      nlohmann::json x = seg(mem.segment);
      x["T_M_A"] = mat(mem.T_M_A);
      jm["members"].push_back(x);
    }
    j["submaps"].push_back(jm);
  }
  j["events"] = nlohmann::json::array();
  for (const auto& e : r.events) {
    j["events"].push_back({{"kind", to_string(e.kind)}, {"time_s", e.time_s}, {"candidate", e.candidate},
                           {"a", seg(e.a)}, {"b", seg(e.b)}, {"w", e.w}, {"agent", e.agent},
                           {"reason", to_string(e.reason)}, {"T_Aa_Ab", mat(e.T_Aa_Ab)}});
  }
  std::printf("%s\n", j.dump().c_str());
  return 0;
}
