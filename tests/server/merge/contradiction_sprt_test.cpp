// The contradiction rules' sequential test against hand-computed values and the session's cases.
#include <gtest/gtest.h>

#include <cmath>

#include "server/merge/contradiction_sprt.hpp"
#include "server/merge/merge_config.hpp"

namespace muitare::server::merge {
namespace {

TEST(ContradictionSprt, LogLikelihoodRatioByHand) {
  const ContradictionTest t;  // 0.25 / 0.75 / 0.01
  EXPECT_NEAR(contradiction_log_likelihood_ratio(1, 0, t), std::log(3.0), 1e-12);
  EXPECT_NEAR(contradiction_log_likelihood_ratio(0, 1, t), -std::log(3.0), 1e-12);
  EXPECT_NEAR(contradiction_log_likelihood_ratio(7, 2, t), 5 * std::log(3.0), 1e-12);
  // ln 100 / ln 3 = 4.19: disagreements must outnumber agreements by 5.
  EXPECT_FALSE(contradiction_significant(4, 0, t));
  EXPECT_TRUE(contradiction_significant(5, 0, t));
  EXPECT_TRUE(contradiction_significant(9, 4, t));
  EXPECT_FALSE(contradiction_significant(9, 5, t));
}

TEST(ContradictionSprt, TheSessionsCases) {
  const ContradictionTest t = MergeConfig{}.contradiction_test;
  // True HIL candidates the share rules rejected: history 4 / 4 and 9 / 8, live 4 against 0 new pairs.
  EXPECT_FALSE(contradiction_significant(4, 4, t));
  EXPECT_FALSE(contradiction_significant(8, 9, t));
  EXPECT_FALSE(contradiction_significant(4, 0, t));
  // The planted aliased rooms of the engine tests: 23 contradictions against 1 pair.
  EXPECT_TRUE(contradiction_significant(23, 1, t));
  // A candidate 1.5 m off at the overlap (session-5 CI log): history 6 disagree / 1 agree.
  EXPECT_TRUE(contradiction_significant(6, 1, t));
}

TEST(ContradictionSprt, TheHistoryRuleIsLessForgiving) {
  const MergeConfig cfg;
  // Session 7: a VM run's 8.6 deg alias had history 1 agree / 5 disagree; the live rule's alpha 0.01 lets
  // that through, the history rule's 0.05 does not (disagreements must outnumber agreements by 3).
  EXPECT_FALSE(contradiction_significant(5, 1, cfg.contradiction_test));
  EXPECT_TRUE(contradiction_significant(5, 1, cfg.history_contradiction_test));
  EXPECT_FALSE(contradiction_significant(4, 2, cfg.history_contradiction_test));
  EXPECT_TRUE(contradiction_significant(3, 0, cfg.history_contradiction_test));
  // The true HIL candidates' history counts stay below it.
  EXPECT_FALSE(contradiction_significant(4, 4, cfg.history_contradiction_test));
  EXPECT_FALSE(contradiction_significant(8, 9, cfg.history_contradiction_test));
}

TEST(ContradictionSprt, AMisconfiguredTestNeverRejects) {
  for (const ContradictionTest bad : {ContradictionTest{0.0, 0.75, 0.01}, ContradictionTest{0.25, 1.0, 0.01},
                                      ContradictionTest{0.6, 0.5, 0.01}, ContradictionTest{0.25, 0.75, 0.0},
                                      ContradictionTest{std::nan(""), 0.75, 0.01}}) {
    EXPECT_FALSE(contradiction_significant(1000, 0, bad));
  }
}

}  // namespace
}  // namespace muitare::server::merge
