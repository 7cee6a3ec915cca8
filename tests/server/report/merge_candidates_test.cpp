#include "server/report/merge_candidates.hpp"

#include <gtest/gtest.h>

namespace muitare::server {
namespace {

TEST(MergeCandidates, JsonHasEveryCountAndTheReasons) {
  MergeCandidateCounts c;
  c.detected = 5;
  c.merged = 1;
  c.open = 1;
  c.rejected = {{"icp-failed", 2}, {"contradicted", 1}};
  const auto j = to_json(c);
  EXPECT_EQ(j["detected"], 5);
  EXPECT_EQ(j["merged"], 1);
  EXPECT_EQ(j["open"], 1);
  EXPECT_EQ(j["rejected"]["icp-failed"], 2);
  EXPECT_EQ(j["rejected"]["contradicted"], 1);
  EXPECT_EQ(j["rejected"].size(), 2u);
}

TEST(MergeCandidates, NothingFoundIsAnEmptyObjectNotNull) {
  const auto j = to_json(MergeCandidateCounts{});
  EXPECT_EQ(j["detected"], 0);
  EXPECT_TRUE(j["rejected"].is_object());
  EXPECT_TRUE(j["rejected"].empty());
  EXPECT_EQ(describe(MergeCandidateCounts{}), "0 candidates");
}

TEST(MergeCandidates, DescriptionListsReasonsMostFirst) {
  MergeCandidateCounts c;
  c.detected = 69;
  c.rejected = {{"contradicted", 17}, {"icp-failed", 52}};
  EXPECT_EQ(describe(c), "69 candidates: 0 merged, 52 icp-failed, 17 contradicted");
  c = {};
  c.detected = 1;
  c.merged = 1;
  EXPECT_EQ(describe(c), "1 candidate: 1 merged");
  c.open = 2;
  c.detected = 3;
  EXPECT_EQ(describe(c), "3 candidates: 1 merged, 2 open");
}

}  // namespace
}  // namespace muitare::server
