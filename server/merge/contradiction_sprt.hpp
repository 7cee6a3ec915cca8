// Whether negative evidence is strong enough to reject a candidate: Wald's sequential probability ratio
// test on the counts of co-located keyframe checks that disagree / agree with its transform. Under a
// true transform a check disagrees with probability p_true (Scan Context stops matching a true
// co-located keyframe beyond about 1 m, and T is a few tenths of a metre off away from the overlap),
// under an alias with p_alias. A share threshold alone rejected true HIL candidates on counts as small
// as 4 disagree / 4 agree (history) or 4 against 0 new pairs (live); the log-likelihood ratio asks the
// counts to be evidence, and it grows as they accumulate (a live candidate is tested at every update).
// Values in, value out.
#pragma once

#include <cmath>

namespace muitare::server::merge {

struct ContradictionTest {
  double p_true = 0.25;   // P(disagree | true T)
  double p_alias = 0.75;  // P(disagree | alias)
  double alpha = 0.01;    // accepted chance of rejecting a true T on this evidence (Wald's A = 1/alpha)
};

// ln [P(counts | alias) / P(counts | true T)].
inline double contradiction_log_likelihood_ratio(int disagree, int agree, const ContradictionTest& t) {
  return disagree * std::log(t.p_alias / t.p_true) + agree * std::log((1.0 - t.p_alias) / (1.0 - t.p_true));
}

// True when the counts reject the true-T hypothesis at the test's level. Probabilities outside
// (0, 1) or p_alias <= p_true make the test never reject (a misconfiguration must not reject everything).
inline bool contradiction_significant(int disagree, int agree, const ContradictionTest& t) {
  if (!(t.p_true > 0 && t.p_true < 1 && t.p_alias > t.p_true && t.p_alias < 1 && t.alpha > 0 && t.alpha < 1))
    return false;
  return contradiction_log_likelihood_ratio(disagree, agree, t) >= std::log(1.0 / t.alpha);
}

}  // namespace muitare::server::merge
