// Where the public reference data is: $MUITARE_REFERENCE_DATA, else the configure-time default.
#pragma once

#include <cstdlib>
#include <string>

namespace muitare::routing::testing {

inline std::string reference_data_dir() {
  if (const char* env = std::getenv("MUITARE_REFERENCE_DATA"); env && *env) return env;
#ifdef MUITARE_ROUTING_TEST_DATA
  return MUITARE_ROUTING_TEST_DATA;
#else
  return {};
#endif
}

}  // namespace muitare::routing::testing
