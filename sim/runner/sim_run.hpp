// A server-only simulation run: the ODE simulator, one real firmware core per robot and the server, all
// on the in-process CAN bus with its timing model, in lock-step simulated time. Deterministic for a seed
// (wall-clock timings are reported, never fed back).
//
//   SimRun run(options);          // throws ScenarioError / std::invalid_argument naming the bad value
//   while (!run.finished()) run.step();
//   RunOutcome out = run.finish();   // writes the report folder
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "server/report/merge_candidates.hpp"
#include "server/report/run_report.hpp"
#include "sim/runner/run_options.hpp"

namespace muitare::sim {

struct RunOutcome {
  server::RunReport report;
  std::string dir;                    // the report folder
  std::vector<std::string> problems;  // what could not be written
  server::MergeCandidateCounts merge_candidates;  // also in report.extra["merge_candidates"]
};

class SimRun {
 public:
  explicit SimRun(const RunOptions& options);
  ~SimRun();
  SimRun(const SimRun&) = delete;
  SimRun& operator=(const SimRun&) = delete;

  void step();            // one physics step of every part
  bool finished() const;  // complete (and returned), time cap, or no progress
  double sim_time_s() const;
  double explored_m3() const;  // explored part of the explorable volume (ground truth)
  int merges() const;
  // Builds the report (and writes it unless dir is empty).
  RunOutcome finish();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The whole run with a progress bar; returns the outcome (report written).
RunOutcome run_simulation(const RunOptions& options);

}  // namespace muitare::sim
