#include "server/explore/local/set_cover.hpp"

#include <algorithm>

namespace muitare::explore {

SetCoverResult greedy_set_cover(const std::vector<std::vector<int>>& sets, const std::vector<int>& weight,
                                int min_gain, int top_k, int max_sets, std::mt19937_64& rng,
                                const std::vector<int>& forced) {
  SetCoverResult result;
  std::vector<char> covered(weight.size(), 0);
  std::vector<int> alive;
  for (int s : forced) {
    if (s < 0 || s >= static_cast<int>(sets.size())) continue;
    result.chosen.push_back(s);
    for (int e : sets[s]) {
      if (e >= 0 && e < static_cast<int>(covered.size()) && !covered[e]) {
        covered[e] = 1;
        result.covered_weight += weight[e];
      }
    }
  }
  for (int i = 0; i < static_cast<int>(sets.size()); ++i) {
    if (!sets[i].empty() && std::find(forced.begin(), forced.end(), i) == forced.end()) alive.push_back(i);
  }
  std::vector<std::pair<int, int>> gains;  // (gain, set)
  const int k = std::max(1, top_k);
  while (static_cast<int>(result.chosen.size()) < max_sets && !alive.empty()) {
    gains.clear();
    std::vector<int> still;
    for (int s : alive) {
      int g = 0;
      for (int e : sets[s]) {
        if (e >= 0 && e < static_cast<int>(covered.size()) && !covered[e]) g += weight[e];
      }
      if (g >= std::max(1, min_gain)) {
        gains.emplace_back(g, s);
        still.push_back(s);
      }
    }
    alive.swap(still);
    if (gains.empty()) break;
    const int m = std::min(k, static_cast<int>(gains.size()));
    // Top m by gain (ties by lower set id, for determinism).
    std::partial_sort(gains.begin(), gains.begin() + m, gains.end(), [](const auto& a, const auto& b) {
      return a.first != b.first ? a.first > b.first : a.second < b.second;
    });
    const int pick = m == 1 ? 0 : static_cast<int>(std::uniform_int_distribution<int>(0, m - 1)(rng));
    const int s = gains[pick].second;
    result.chosen.push_back(s);
    result.covered_weight += gains[pick].first;
    for (int e : sets[s]) {
      if (e >= 0 && e < static_cast<int>(covered.size())) covered[e] = 1;
    }
    alive.erase(std::find(alive.begin(), alive.end(), s));
  }
  return result;
}

}  // namespace muitare::explore
