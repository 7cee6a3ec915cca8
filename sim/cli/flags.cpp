#include "sim/cli/flags.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>

namespace muitare::sim::cli {

Flags::Flags(int argc, char** argv, const std::set<std::string>& known) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a.rfind("--", 0) == 0) {
      const std::string name = a.substr(2);
      if (!known.count(name)) throw UsageError("unknown flag --" + name);
      if (i + 1 >= argc) throw UsageError("flag --" + name + " needs a value");
      values_[name] = argv[++i];
    } else {
      positionals_.push_back(a);
    }
  }
}

std::string Flags::text(const std::string& name, const std::string& fallback) const {
  auto it = values_.find(name);
  return it == values_.end() ? fallback : it->second;
}

double Flags::number(const std::string& name, double fallback, double lo, double hi) const {
  auto it = values_.find(name);
  if (it == values_.end()) return fallback;
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(it->second.c_str(), &end);
  if (errno || end == it->second.c_str() || *end || !std::isfinite(v) || v < lo || v > hi)
    throw UsageError("flag --" + name + ": '" + it->second + "' is not a number in [" + std::to_string(lo) + ", " +
                     std::to_string(hi) + "]");
  return v;
}

int64_t Flags::integer(const std::string& name, int64_t fallback, int64_t lo, int64_t hi) const {
  auto it = values_.find(name);
  if (it == values_.end()) return fallback;
  char* end = nullptr;
  errno = 0;
  const long long v = std::strtoll(it->second.c_str(), &end, 10);
  if (errno || end == it->second.c_str() || *end || v < lo || v > hi)
    throw UsageError("flag --" + name + ": '" + it->second + "' is not an integer in [" + std::to_string(lo) + ", " +
                     std::to_string(hi) + "]");
  return v;
}

uint64_t Flags::seed(const std::string& name, uint64_t fallback) const {
  auto it = values_.find(name);
  if (it == values_.end()) return fallback;
  char* end = nullptr;
  errno = 0;
  if (!it->second.empty() && it->second[0] == '-') throw UsageError("flag --" + name + " must not be negative");
  const unsigned long long v = std::strtoull(it->second.c_str(), &end, 10);
  if (errno || end == it->second.c_str() || *end) throw UsageError("flag --" + name + ": '" + it->second + "' is not a seed");
  return v;
}

}  // namespace muitare::sim::cli
