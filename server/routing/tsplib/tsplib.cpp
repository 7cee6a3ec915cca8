#include "server/routing/tsplib/tsplib.hpp"

#include <charconv>
#include <cmath>
#include <cstdlib>

namespace muitare::routing::tsplib {
namespace {

std::string_view trim(std::string_view s) {
  const auto first = s.find_first_not_of(" \t\r");
  if (first == std::string_view::npos) return {};
  const auto last = s.find_last_not_of(" \t\r");
  return s.substr(first, last - first + 1);
}

// Splits on whitespace.
std::vector<std::string_view> fields(std::string_view s) {
  std::vector<std::string_view> out;
  size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t' || s[i] == '\r')) ++i;
    size_t j = i;
    while (j < s.size() && s[j] != ' ' && s[j] != '\t' && s[j] != '\r') ++j;
    if (j > i) out.push_back(s.substr(i, j - i));
    i = j;
  }
  return out;
}

bool to_long(std::string_view s, long& out) {
  const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

bool to_double(std::string_view s, double& out) {
  const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
  return r.ec == std::errc() && r.ptr == s.data() + s.size() && std::isfinite(out);
}

ParseResult fail(int line, const std::string& what) {
  ParseResult r;
  r.error = "line " + std::to_string(line) + ": " + what;
  return r;
}

}  // namespace

ParseResult parse(std::string_view text) {
  ParseResult result;
  Instance& inst = result.instance;
  long dimension = -1;
  bool in_coords = false;
  bool saw_type = false;
  bool saw_weight_type = false;
  std::vector<char> seen;
  long coords_read = 0;
  int line_no = 0;
  size_t pos = 0;
  while (pos <= text.size()) {
    size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    const std::string_view line = trim(text.substr(pos, end - pos));
    pos = end + 1;
    ++line_no;
    if (line.empty()) continue;
    if (line == "EOF") break;
    if (in_coords) {
      const auto f = fields(line);
      long id = 0;
      if (f.size() != 3 || !to_long(f[0], id)) {
        // A keyword after the coordinates (e.g. DISPLAY_DATA_SECTION) ends them.
        if (!f.empty() && !to_long(f[0], id) && coords_read == dimension) break;
        return fail(line_no, "expected 'id x y' in NODE_COORD_SECTION, got '" + std::string(line) + "'");
      }
      if (id < 1 || id > dimension) return fail(line_no, "node id " + std::to_string(id) + " outside 1..DIMENSION");
      if (seen[id - 1]) return fail(line_no, "node id " + std::to_string(id) + " repeated");
      double x = 0;
      double y = 0;
      if (!to_double(f[1], x) || !to_double(f[2], y)) return fail(line_no, "coordinates are not finite numbers");
      seen[id - 1] = 1;
      inst.x[id - 1] = x;
      inst.y[id - 1] = y;
      ++coords_read;
      continue;
    }
    if (line == "NODE_COORD_SECTION") {
      if (dimension < 0) return fail(line_no, "NODE_COORD_SECTION before DIMENSION");
      if (!saw_weight_type) return fail(line_no, "NODE_COORD_SECTION before EDGE_WEIGHT_TYPE");
      in_coords = true;
      continue;
    }
    const auto colon = line.find(':');
    if (colon == std::string_view::npos) return fail(line_no, "expected 'KEY : value', got '" + std::string(line) + "'");
    const std::string_view key = trim(line.substr(0, colon));
    const std::string_view value = trim(line.substr(colon + 1));
    if (key == "NAME") {
      inst.name = std::string(value);
    } else if (key == "TYPE") {
      if (value != "TSP") return fail(line_no, "TYPE " + std::string(value) + " not supported (only TSP)");
      saw_type = true;
    } else if (key == "DIMENSION") {
      if (dimension >= 0) return fail(line_no, "DIMENSION repeated");
      if (!to_long(value, dimension) || dimension < 2 || dimension > kMaxDimension) {
        return fail(line_no, "DIMENSION must be an integer in 2.." + std::to_string(kMaxDimension));
      }
      inst.x.assign(dimension, 0.0);
      inst.y.assign(dimension, 0.0);
      seen.assign(dimension, 0);
    } else if (key == "EDGE_WEIGHT_TYPE") {
      if (value != "EUC_2D") return fail(line_no, "EDGE_WEIGHT_TYPE " + std::string(value) + " not supported (only EUC_2D)");
      saw_weight_type = true;
    } else if (key == "COMMENT" || key == "DISPLAY_DATA_TYPE" || key == "NODE_COORD_TYPE") {
      // free text, or a value that does not change the distances
    } else {
      return fail(line_no, "unknown keyword '" + std::string(key) + "'");
    }
  }
  if (!saw_type) return fail(line_no, "missing TYPE");
  if (!in_coords) return fail(line_no, "missing NODE_COORD_SECTION");
  if (coords_read != dimension) {
    return fail(line_no, "NODE_COORD_SECTION has " + std::to_string(coords_read) + " nodes, DIMENSION says " +
                             std::to_string(dimension));
  }
  result.ok = true;
  return result;
}

std::vector<double> euclidean_matrix(const Instance& inst) {
  const size_t n = inst.x.size();
  std::vector<double> d(n * n, 0.0);
  for (size_t i = 0; i < n; ++i) {
    for (size_t j = 0; j < n; ++j) {
      const double dx = inst.x[i] - inst.x[j];
      const double dy = inst.y[i] - inst.y[j];
      d[i * n + j] = std::sqrt(dx * dx + dy * dy);
    }
  }
  return d;
}

}  // namespace muitare::routing::tsplib
