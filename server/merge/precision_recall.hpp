// Precision-recall of place recognition: one scored answer per query in, the curve out. Pure.
// A query answers with its best match and a score (lower = more confident, e.g. the Scan Context
// distance); the answer is accepted when score < threshold. Precision = correct accepted / accepted;
// recall = correct accepted / queries that have a true revisit (a stored keyframe near the query).
#pragma once

#include <vector>

namespace muitare::server::merge {

struct PlaceQuery {
  double score = 1.0;     // lower is more confident; accepted when below the threshold
  bool correct = false;   // the answer is a keyframe truly near the query
  bool revisit = false;   // a true revisit exists among the stored keyframes (recall's denominator)
};

struct PrPoint {
  double threshold = 0;
  double precision = 1;  // 1 when nothing is accepted
  double recall = 0;
  int accepted = 0, correct = 0;
};

struct PrCurve {
  std::vector<PrPoint> points;   // one per distinct score, thresholds increasing
  int queries = 0, revisits = 0;
  double recall_at_full_precision = 0;  // the largest recall at any threshold with precision exactly 1
  double max_f1 = 0;
};

// The curve over every distinct score (a threshold just above each one).
PrCurve precision_recall(const std::vector<PlaceQuery>& queries);

}  // namespace muitare::server::merge
