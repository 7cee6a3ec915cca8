#include "server/routing/search_context.hpp"

#include <algorithm>

namespace muitare::routing {

SearchContext make_context(CostView cost, const std::vector<int>& customers, bool nonempty_routes) {
  SearchContext ctx;
  ctx.cost = cost;
  ctx.customers = customers;
  ctx.nonempty_routes = nonempty_routes;
  ctx.near.assign(cost.n, {});
  for (int u = 0; u < cost.n; ++u) {
    auto& list = ctx.near[u];
    list.reserve(customers.size());
    for (int v : customers) {
      if (v != u) list.push_back(v);
    }
    auto proximity = [&](int v) { return std::min(cost(u, v), cost(v, u)); };
    auto closer = [&](int a, int b) {
      const double pa = proximity(a);
      const double pb = proximity(b);
      return pa < pb || (pa == pb && a < b);
    };
    // Only the nearest kNearListSize are ever used; keeping them short bounds memory at large n.
    if (list.size() > static_cast<size_t>(kNearListSize)) {
      std::partial_sort(list.begin(), list.begin() + kNearListSize, list.end(), closer);
      list.resize(kNearListSize);
    } else {
      std::sort(list.begin(), list.end(), closer);
    }
  }
  return ctx;
}

}  // namespace muitare::routing
