#include "server/merge/inner_connection.hpp"

#include <gtest/gtest.h>

namespace muitare::server::merge {
namespace {

TEST(InnerConnection, Eq1ByHand) {
  // Three pairs at Scan Context distance 0.2: ||F_i - F_j||^2 = 3 * 0.04 = 0.12.
  // exp(-(0.12 + 20) / (2 * 9 + 1e-6)) = 0.327005687...
  EXPECT_NEAR(inner_connection(0.12, 3, 20.0, 1e-6), 0.32700568736617713, 1e-12);
  // exp(-(0.5 + 2) / (2 * 4 + 0.1)) = 0.734443672
  EXPECT_NEAR(inner_connection(0.5, 2, 2.0, 0.1), 0.7344436719297311, 1e-12);
  // Seven clean pairs reach the default threshold 0.8: exp(-20.28 / 98) = 0.81307
  EXPECT_NEAR(inner_connection(7 * 0.04, 7, 20.0, 1e-6), 0.8130694299415373, 1e-12);
}

TEST(InnerConnection, GrowsWithOverlapAndFallsWithDescriptorDistance) {
  EXPECT_LT(inner_connection(0.1, 3, 20, 1e-6), inner_connection(0.1, 4, 20, 1e-6));
  EXPECT_GT(inner_connection(0.1, 3, 20, 1e-6), inner_connection(0.9, 3, 20, 1e-6));
  EXPECT_NEAR(inner_connection(0.0, 0, 20, 1e-6), 0.0, 1e-12);  // no overlap, no connection
}

TEST(TravelEstimate, Eq2ByHand) {
  const double w = inner_connection(0.5, 2, 2.0, 0.1);
  // 2 * (1/ln(0.7344) - 1/ln(0.8)) = 2.48284
  EXPECT_NEAR(travel_estimate(w, 0.8, 2.0), 2.482840235449104, 1e-9);
  EXPECT_EQ(travel_estimate(0.9, 0.8, 2.0), 0.0);  // already above the threshold
  EXPECT_GT(travel_estimate(0.1, 0.8, 20.0), travel_estimate(0.5, 0.8, 20.0));  // weaker needs longer
}

TEST(VerificationGain, Eq3ByHand) {
  // (0.6 - 0.4 + 0.3) / (|20 - 10| + 1) = 0.0454545
  EXPECT_NEAR(verification_gain(0.6, 0.4, 20.0, 10.0, 0.3, 1.0), 0.045454545454545456, 1e-12);
  // No progress: decays like C_eps / dt.
  EXPECT_NEAR(verification_gain(0.4, 0.4, 40.0, 10.0, 0.3, 1.0), 0.3 / 31.0, 1e-12);
}

}  // namespace
}  // namespace muitare::server::merge
