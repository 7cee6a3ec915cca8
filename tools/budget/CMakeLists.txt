# tools/budget: `make budget` (tools/budget/run, Python) and bench-budget, the bus load model it reads.
if(TARGET muitare_bus AND TARGET muitare_protocol)
  add_library(muitare_budget_model STATIC model/bus_load_model.cpp)
  target_link_libraries(muitare_budget_model PUBLIC muitare_protocol muitare_bus)
  muitare_embedded(muitare_budget_model)
  add_executable(bench-budget model/main.cpp)
  target_link_libraries(bench-budget PRIVATE muitare_budget_model)
endif()
