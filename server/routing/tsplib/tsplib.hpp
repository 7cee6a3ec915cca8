// TSPLIB reader for coordinate instances (EUC_2D) and the min-max mTSP benchmark convention: real
// Euclidean distances, no rounding. Parses text (no file I/O); every malformed input gives an error
// message naming the line, never a crash.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace muitare::routing::tsplib {

struct Instance {
  std::string name;
  std::vector<double> x;  // node i (0-based) is TSPLIB node i+1
  std::vector<double> y;
};

struct ParseResult {
  bool ok = false;
  std::string error;  // "line N: ..." when not ok
  Instance instance;
};

// The solver works on a dense n*n matrix; 5000 nodes is 200 MB of doubles.
constexpr int kMaxDimension = 5000;

ParseResult parse(std::string_view text);

// Row-major n*n matrix of real Euclidean distances between the coordinates.
std::vector<double> euclidean_matrix(const Instance& instance);

}  // namespace muitare::routing::tsplib
