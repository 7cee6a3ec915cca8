#include "server/report/run_report.hpp"

#include <filesystem>
#include <fstream>
#include <sstream>

#include "server/report/gnuplot.hpp"

namespace muitare::server {
namespace {

nlohmann::json optional_json(const std::optional<double>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
}

}  // namespace

nlohmann::json to_json(const TimingSummary& s) {
  return {{"median", s.median}, {"p99", s.p99}, {"max", s.max}, {"mean", s.mean}, {"count", s.count}};
}

nlohmann::json to_json(const RunReport& r) {
  nlohmann::json merges = nlohmann::json::array();
  for (const auto& m : r.merges) {
    merges.push_back({{"agents", m.agents},
                      {"time_s", m.time_s},
                      {"trans_err_m", optional_json(m.trans_err_m)},
                      {"rot_err_deg", optional_json(m.rot_err_deg)},
                      {"wrong", m.wrong},
                      {"trans_err_start_m", optional_json(m.trans_err_start_m)},
                      {"rot_err_start_deg", optional_json(m.rot_err_start_deg)},
                      {"judged", m.judged.empty() ? nlohmann::json(nullptr) : nlohmann::json(m.judged)},
                      {"verification_distance_m", m.verification_distance_m}});
  }
  nlohmann::json j = {
      {"strategy", r.strategy},
      {"agents", r.agents},
      {"seed", r.seed},
      {"world", r.world},
      {"sim_time_s", r.sim_time_s},
      {"wall_time_s", r.wall_time_s},
      {"exploration_time_s", optional_json(r.exploration_time_s)},
      {"explored_volume_m3", optional_json(r.explored_volume_m3)},
      {"explorable_volume_m3", optional_json(r.explorable_volume_m3)},
      {"explored_share", (r.explored_volume_m3 && r.explorable_volume_m3 && *r.explorable_volume_m3 > 0)
                             ? nlohmann::json(*r.explored_volume_m3 / *r.explorable_volume_m3)
                             : nlohmann::json(nullptr)},
      {"merges", merges},
      {"wrong_merges", r.wrong_merges},
      {"bandwidth_kBps_per_agent", r.bandwidth_kBps_per_agent},
      {"bus_load_pct", r.bus_load_pct},
      {"plan_local_ms", to_json(r.plan_local_ms)},
      {"plan_global_ms", to_json(r.plan_global_ms)},
      {"distance_per_agent_m", r.distance_per_agent_m},
      {"verification_distance_m", r.verification_distance_m},
      {"end_reason", r.end_reason},
      {"firmware", r.firmware.is_null() ? nlohmann::json::object() : r.firmware},
  };
  if (!r.extra.is_null()) j["extra"] = r.extra;
  return j;
}

std::vector<std::string> write_run_report(const std::string& dir, const RunReport& r) {
  std::vector<std::string> problems;
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return {"cannot create " + dir + ": " + ec.message()};

  {
    std::ofstream out(dir + "/summary.json");
    out << to_json(r).dump(2) << "\n";
    if (!out) problems.push_back("cannot write " + dir + "/summary.json");
  }
  const std::string csv = dir + "/timeline.csv";
  {
    std::ofstream out(csv);
    out << "t_s,explored_m3,merges,submaps,bus_load_pct,keyframes\n";
    for (const auto& row : r.timeline)
      out << row.t_s << ',' << row.explored_m3 << ',' << row.merges << ',' << row.submaps << ','
          << row.bus_load_pct << ',' << row.keyframes << '\n';
    if (!out) problems.push_back("cannot write " + csv);
  }
  if (!r.timeline.empty()) {
    std::ostringstream gp;
    gp << "set terminal pngcairo size 900,540 noenhanced\n"
       << "set output " << gnuplot_quote(dir + "/explored_volume.png") << "\n"
       << "set datafile separator ','\nset key left top\nset grid\n"
       << "set title " << gnuplot_quote(r.world + ", " + std::to_string(r.agents) + " agents, " + r.strategy)
       << "\nset xlabel 'time [s]'\nset ylabel 'explored volume [m^3]'\n";
    for (const auto& m : r.merges)
      gp << "set arrow from " << m.time_s << ", graph 0 to " << m.time_s << ", graph 1 nohead dt 2 lc rgb "
         << (m.wrong ? "'red'" : "'gray'") << "\n";
    gp << "plot " << gnuplot_quote(csv) << " using 1:2 skip 1 with lines lw 2 title " << gnuplot_quote(r.strategy);
    if (r.explorable_volume_m3)
      gp << ", " << *r.explorable_volume_m3 << " with lines dt 3 lc rgb 'black' title 'explorable'";
    gp << "\n";
    const std::string err = run_gnuplot(gp.str());
    if (!err.empty()) problems.push_back("explored_volume.png: " + err);
  }
  return problems;
}

}  // namespace muitare::server
