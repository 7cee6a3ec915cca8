// TSPLIB reader: good files, the shipped benchmark files, and every kind of malformed text.
#include "server/routing/tsplib/tsplib.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "tests/server/routing/reference_data.hpp"

namespace muitare::routing::tsplib {
namespace {

const char* kGood =
    "NAME : tiny\nCOMMENT : four nodes\nTYPE : TSP\nDIMENSION : 4\nEDGE_WEIGHT_TYPE : EUC_2D\n"
    "NODE_COORD_SECTION\n1 0 0\n2 3 4\n4 0 4\n3 3.5e0 0\nEOF\n";

TEST(Tsplib, ParsesCoordinatesAndBuildsRealEuclideanDistances) {
  const ParseResult r = parse(kGood);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.instance.name, "tiny");
  ASSERT_EQ(r.instance.x.size(), 4u);
  EXPECT_DOUBLE_EQ(r.instance.x[2], 3.5);  // node 3 given after node 4
  const auto d = euclidean_matrix(r.instance);
  EXPECT_DOUBLE_EQ(d[0 * 4 + 1], 5.0);
  EXPECT_DOUBLE_EQ(d[1 * 4 + 0], 5.0);
  EXPECT_DOUBLE_EQ(d[0 * 4 + 3], 4.0);
  EXPECT_NEAR(d[1 * 4 + 3], 3.0, 1e-12);
  EXPECT_NEAR(d[1 * 4 + 2], std::sqrt(0.25 + 16.0), 1e-12);
}

TEST(Tsplib, ToleratesCrlfMissingEofAndSpacingVariants) {
  const ParseResult r =
      parse("NAME: t\r\nTYPE: TSP\r\nDIMENSION:3\r\nEDGE_WEIGHT_TYPE:  EUC_2D\r\nNODE_COORD_SECTION\r\n"
            "  1   0 0\r\n2\t1 0\r\n3 0 1\r\n");
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.instance.x.size(), 3u);
}

TEST(Tsplib, RejectsMalformedText) {
  const std::string head = "NAME : t\nTYPE : TSP\nDIMENSION : 3\nEDGE_WEIGHT_TYPE : EUC_2D\nNODE_COORD_SECTION\n";
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"", "missing TYPE"},
      {"garbage\n", "KEY : value"},
      {"TYPE : ATSP\n", "not supported"},
      {"TYPE : TSP\nDIMENSION : -3\n", "DIMENSION"},
      {"TYPE : TSP\nDIMENSION : abc\n", "DIMENSION"},
      {"TYPE : TSP\nDIMENSION : 99999999999999999999\n", "DIMENSION"},
      {"TYPE : TSP\nDIMENSION : 3\nDIMENSION : 3\n", "repeated"},
      {"TYPE : TSP\nDIMENSION : 3\nEDGE_WEIGHT_TYPE : GEO\n", "not supported"},
      {"TYPE : TSP\nEDGE_WEIGHT_TYPE : EUC_2D\nNODE_COORD_SECTION\n1 0 0\n", "before DIMENSION"},
      {"TYPE : TSP\nDIMENSION : 3\nNODE_COORD_SECTION\n", "before EDGE_WEIGHT_TYPE"},
      {"TYPE : TSP\nDIMENSION : 3\nEDGE_WEIGHT_TYPE : EUC_2D\n", "missing NODE_COORD_SECTION"},
      {head + "1 0 0\n2 1 1\nEOF\n", "has 2 nodes"},
      {head + "1 0 0\n1 1 1\n3 1 1\n", "repeated"},
      {head + "1 0 0\n2 1 1\n4 1 1\n", "outside"},
      {head + "1 0 0\n2 1 1\n0 1 1\n", "outside"},
      {head + "1 0 0\n2 1\n3 1 1\n", "expected 'id x y'"},
      {head + "1 0 0\n2 1 1 5\n3 1 1\n", "expected 'id x y'"},
      {head + "1 0 0\n2 nan 1\n3 1 1\n", "finite"},
      {head + "1 0 0\n2 inf 1\n3 1 1\n", "finite"},
      {head + "1 0 0\n2 1e999 1\n3 1 1\n", "finite"},
      {head + "1 0 0\n2 1x 1\n3 1 1\n", "finite"},
      {"TYPE : TSP\nFOO : bar\n", "unknown keyword"},
  };
  for (const auto& [text, expected] : bad) {
    const ParseResult r = parse(text);
    EXPECT_FALSE(r.ok) << text;
    EXPECT_NE(r.error.find(expected), std::string::npos) << "text:\n" << text << "error: " << r.error;
    EXPECT_EQ(r.error.rfind("line ", 0), 0u) << r.error;
  }
}

TEST(Tsplib, SurvivesRandomBytesAndTruncations) {
  std::mt19937_64 rng(42);
  const std::string good = kGood;
  for (int i = 0; i < 2000; ++i) {
    std::string text = good.substr(0, rng() % (good.size() + 1));
    const int flips = static_cast<int>(rng() % 4);
    for (int f = 0; f < flips && !text.empty(); ++f) text[rng() % text.size()] = static_cast<char>(rng() % 256);
    const ParseResult r = parse(text);
    if (r.ok) {
      EXPECT_GE(r.instance.x.size(), 2u);
    } else {
      EXPECT_FALSE(r.error.empty());
    }
  }
}

TEST(Tsplib, ParsesEveryShippedBenchmarkInstance) {
  const std::string data = muitare::routing::testing::reference_data_dir();
  if (data.empty()) GTEST_SKIP() << "MUITARE_REFERENCE_DATA not set: cannot reach the mtsp instances";
  const std::filesystem::path dir = std::filesystem::path(data) / "mtsp" / "instances";
  if (!std::filesystem::is_directory(dir)) GTEST_SKIP() << dir << " is absent";
  int count = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() != ".tsp") continue;
    std::ifstream f(entry.path());
    std::stringstream ss;
    ss << f.rdbuf();
    const ParseResult r = parse(ss.str());
    EXPECT_TRUE(r.ok) << entry.path() << ": " << r.error;
    ++count;
  }
  EXPECT_GE(count, 11);
}

}  // namespace
}  // namespace muitare::routing::tsplib
