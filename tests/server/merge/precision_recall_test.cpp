#include "server/merge/precision_recall.hpp"

#include <gtest/gtest.h>

#include <limits>

namespace muitare::server::merge {
namespace {

TEST(PrecisionRecall, HandComputedCurve) {
  // Scores 0.1 (correct), 0.2 (correct), 0.3 (wrong), 0.4 (correct); 5 queries have a true revisit.
  std::vector<PlaceQuery> q = {{0.3, false, true}, {0.1, true, true}, {0.4, true, true}, {0.2, true, true},
                               {0.9, false, true}, {0.5, false, false}};
  const PrCurve c = precision_recall(q);
  EXPECT_EQ(c.queries, 6);
  EXPECT_EQ(c.revisits, 5);
  ASSERT_EQ(c.points.size(), 6u);
  EXPECT_DOUBLE_EQ(c.points[1].precision, 1.0);
  EXPECT_DOUBLE_EQ(c.points[1].recall, 0.4);
  EXPECT_DOUBLE_EQ(c.points[2].precision, 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(c.points[3].precision, 0.75);
  EXPECT_DOUBLE_EQ(c.points[3].recall, 0.6);
  EXPECT_DOUBLE_EQ(c.recall_at_full_precision, 0.4);  // the first wrong answer ends it
  EXPECT_NEAR(c.max_f1, 2 * 0.75 * 0.6 / 1.35, 1e-12);
}

TEST(PrecisionRecall, TiesEnterTogetherAndHostileScoresAreNeverAccepted) {
  std::vector<PlaceQuery> q = {{0.2, true, true}, {0.2, false, true},
                               {std::numeric_limits<double>::quiet_NaN(), true, true},
                               {std::numeric_limits<double>::infinity(), true, true}};
  const PrCurve c = precision_recall(q);
  ASSERT_EQ(c.points.size(), 1u);
  EXPECT_EQ(c.points[0].accepted, 2);
  EXPECT_DOUBLE_EQ(c.recall_at_full_precision, 0.0);
  EXPECT_EQ(c.revisits, 4);
  EXPECT_TRUE(precision_recall({}).points.empty());
}

}  // namespace
}  // namespace muitare::server::merge
