// Host side of the golden vectors: prints the scenario's lines (firmware/mcu/golden/expected.txt is
// this program's output, recorded). `fw-golden > firmware/mcu/golden/expected.txt` re-records it.
#include <cstdio>

#include "firmware/golden/golden_scenario.hpp"

int main() {
  static muitare::firmware::golden::GoldenScenario scenario(nullptr);
  const auto st = scenario.run([](const char* line) { std::printf("%s\n", line); }, nullptr);
  return st == muitare::Status::kOk ? 0 : 1;
}
