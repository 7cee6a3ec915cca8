// Validation of a routing Problem before any search: sizes, depot indices, cost values.
#pragma once

#include <string>

#include "server/routing/mdvrp.hpp"

namespace muitare::routing {

struct ProblemCheck {
  SolveStatus status = SolveStatus::kFeasible;  // kFeasible: the problem can be solved
  std::string message;
  bool ok() const { return status == SolveStatus::kFeasible; }
};

ProblemCheck check_problem(const Problem& problem);

}  // namespace muitare::routing
