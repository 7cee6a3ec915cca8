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
    std::stable_sort(list.begin(), list.end(), [&](int a, int b) { return proximity(a) < proximity(b); });
  }
  return ctx;
}

}  // namespace muitare::routing
