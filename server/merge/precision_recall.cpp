#include "server/merge/precision_recall.hpp"

#include <algorithm>
#include <cmath>

namespace muitare::server::merge {

PrCurve precision_recall(const std::vector<PlaceQuery>& queries) {
  PrCurve out;
  std::vector<PlaceQuery> q;
  for (const auto& x : queries) {
    if (std::isfinite(x.score)) q.push_back(x);  // a non-finite score is never accepted
    if (x.revisit) ++out.revisits;
  }
  out.queries = static_cast<int>(queries.size());
  std::sort(q.begin(), q.end(), [](const PlaceQuery& a, const PlaceQuery& b) { return a.score < b.score; });
  int accepted = 0, correct = 0;
  for (size_t i = 0; i < q.size(); ++i) {
    ++accepted;
    if (q[i].correct) ++correct;
    if (i + 1 < q.size() && q[i + 1].score == q[i].score) continue;  // ties enter together
    PrPoint p;
    p.threshold = q[i].score;
    p.accepted = accepted;
    p.correct = correct;
    p.precision = static_cast<double>(correct) / accepted;
    p.recall = out.revisits > 0 ? static_cast<double>(correct) / out.revisits : 0.0;
    if (correct == accepted) out.recall_at_full_precision = std::max(out.recall_at_full_precision, p.recall);
    if (p.precision + p.recall > 0) out.max_f1 = std::max(out.max_f1, 2 * p.precision * p.recall / (p.precision + p.recall));
    out.points.push_back(p);
  }
  return out;
}

}  // namespace muitare::server::merge
