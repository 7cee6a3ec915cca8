// The hardware-in-loop ground-truth file as the server reads it: the contract's layout, malformed and
// hostile files refused with a reason, interpolation of poses, explored volume at a time.
#include <gtest/gtest.h>

#include <cmath>

#include "server/cli/ground_truth.hpp"

namespace muitare::server::cli {
namespace {

const char* kGood = R"({
  "world": "rooms", "explorable_volume_m3": 120.5, "clock": "unix",
  "timeline": [ {"t_unix_s": 1000.0, "explored_m3": 0.0}, {"t_unix_s": 1002.0, "explored_m3": 30.0},
                {"t_unix_s": 1001.0, "explored_m3": 10.0} ],
  "robots": [ {"node": 1, "trajectory": [ {"t_unix_s": 1000.0, "x": 0, "y": 0, "z": 0, "yaw": 3.1},
                                          {"t_unix_s": 1002.0, "x": 4, "y": 2, "z": 0, "yaw": -3.1} ]},
              {"node": 2, "trajectory": [ {"t_unix_s": 1000.0, "x": 10, "y": 0, "z": 1, "yaw": 0} ]} ]
})";

TEST(GroundTruth, ReadsTheContractLayout) {
  std::string err;
  const auto g = parse_ground_truth(kGood, &err);
  ASSERT_TRUE(g) << err;
  EXPECT_EQ(g->world, "rooms");
  EXPECT_DOUBLE_EQ(*g->explorable_volume_m3, 120.5);
  ASSERT_EQ(g->explored.size(), 3u);
  EXPECT_DOUBLE_EQ(g->explored[1].second, 10.0) << "sorted by time";
  EXPECT_EQ(g->trajectories.size(), 2u);
}

TEST(GroundTruth, ExploredAtATime) {
  const auto g = parse_ground_truth(kGood, nullptr);
  ASSERT_TRUE(g);
  EXPECT_DOUBLE_EQ(*explored_at(*g, 999.0), 0.0);
  EXPECT_DOUBLE_EQ(*explored_at(*g, 1001.5), 10.0);
  EXPECT_DOUBLE_EQ(*explored_at(*g, 5000.0), 30.0);
  EXPECT_FALSE(explored_at(GroundTruth{}, 1000.0));
}

TEST(GroundTruth, PosesInterpolatedAndHeldAtTheEnds) {
  const auto g = parse_ground_truth(kGood, nullptr);
  ASSERT_TRUE(g);
  const auto mid = T_W_B_at(*g, 1, 1001.0);
  ASSERT_TRUE(mid);
  EXPECT_NEAR(mid->translation().x(), 2.0, 1e-9);
  EXPECT_NEAR(mid->translation().y(), 1.0, 1e-9);
  // Yaw 3.1 -> -3.1 goes the short way round, through pi.
  const double yaw = std::atan2(mid->linear()(1, 0), mid->linear()(0, 0));
  EXPECT_NEAR(std::abs(yaw), M_PI, 1e-6);
  EXPECT_NEAR(T_W_B_at(*g, 1, 0.0)->translation().x(), 0.0, 1e-12);
  EXPECT_NEAR(T_W_B_at(*g, 1, 9999.0)->translation().x(), 4.0, 1e-12);
  EXPECT_NEAR(T_W_B_at(*g, 2, 1001.0)->translation().z(), 1.0, 1e-12);
  EXPECT_FALSE(T_W_B_at(*g, 3, 1001.0));
  EXPECT_NEAR(path_length_m(*g, 1), std::sqrt(20.0), 1e-9);
  EXPECT_EQ(path_length_m(*g, 7), 0.0);
}

TEST(GroundTruth, RefusesMalformedFilesWithAReason) {
  const char* bad[] = {
      "",
      "not json",
      "[1, 2, 3]",
      R"({"clock": "monotonic"})",
      R"({"timeline": {"t_unix_s": 1}})",
      R"({"timeline": [ {"t_unix_s": 1} ]})",
      R"({"timeline": [ {"t_unix_s": "soon", "explored_m3": 1} ]})",
      R"({"robots": [ {"node": 0, "trajectory": []} ]})",
      R"({"robots": [ {"node": 1.5, "trajectory": []} ]})",
      R"({"robots": [ {"node": 1} ]})",
      R"({"robots": [ {"node": 1, "trajectory": [ {"t_unix_s": 1, "x": 0, "y": 0, "z": 0} ]} ]})",
      R"({"explorable_volume_m3": "big"})",
      R"({"timeline": [ {"t_unix_s": 1e400, "explored_m3": 1} ]})",
      R"({"world": "rooms", "timeline": [)",
  };
  for (const char* text : bad) {
    std::string err;
    EXPECT_FALSE(parse_ground_truth(text, &err)) << text;
    EXPECT_EQ(err.rfind("ground truth: ", 0), 0u) << text << " -> " << err;
  }
}

TEST(GroundTruth, MissingFileSaysSo) {
  std::string err;
  EXPECT_FALSE(read_ground_truth("/nonexistent/ground_truth.json", &err));
  EXPECT_NE(err.find("cannot read"), std::string::npos) << err;
}

TEST(GroundTruth, EmptyObjectIsAnEmptyTruth) {
  const auto g = parse_ground_truth("{}", nullptr);
  ASSERT_TRUE(g);
  EXPECT_FALSE(g->explorable_volume_m3);
  EXPECT_TRUE(g->trajectories.empty());
}

}  // namespace
}  // namespace muitare::server::cli
