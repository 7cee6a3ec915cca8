// Minimal flag parsing for muitare-sim subcommands: "--name value" pairs and positionals, with every
// value checked (a bad or unknown flag is a UsageError naming it).
#pragma once

#include <cstdint>
#include <map>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace muitare::sim::cli {

class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Flags {
 public:
  // argv[0] is the subcommand name; `known` lists the flags it accepts (without "--").
  Flags(int argc, char** argv, const std::set<std::string>& known);
  const std::vector<std::string>& positionals() const { return positionals_; }
  bool has(const std::string& name) const { return values_.count(name) != 0; }
  std::string text(const std::string& name, const std::string& fallback) const;
  double number(const std::string& name, double fallback, double lo, double hi) const;
  int64_t integer(const std::string& name, int64_t fallback, int64_t lo, int64_t hi) const;
  uint64_t seed(const std::string& name, uint64_t fallback) const;

 private:
  std::map<std::string, std::string> values_;
  std::vector<std::string> positionals_;
};

}  // namespace muitare::sim::cli
