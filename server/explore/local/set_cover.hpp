// Randomized greedy weighted set cover (TARE's viewpoint selection): repeatedly take, at random among the
// top_k sets by marginal gain, a set until no set adds min_gain or max_sets are taken.
#pragma once

#include <random>
#include <vector>

namespace muitare::explore {

struct SetCoverResult {
  std::vector<int> chosen;  // set ids in the order taken
  int covered_weight = 0;
};

// sets[i]: element ids covered by set i; weight[e]: weight of element e (> 0).
// forced: set ids taken first, in that order, whatever their gain.
SetCoverResult greedy_set_cover(const std::vector<std::vector<int>>& sets, const std::vector<int>& weight,
                                int min_gain, int top_k, int max_sets, std::mt19937_64& rng,
                                const std::vector<int>& forced = {});

}  // namespace muitare::explore
