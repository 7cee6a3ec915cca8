# Tests of make budget: the bus load model (tools/budget/model) and tools/budget/run as a process.
if(TARGET muitare_budget_model)
  muitare_test(test_tools_budget_model SOURCES bus_load_model_test.cpp LIBS muitare_budget_model)
  muitare_embedded(test_tools_budget_model)
  # Runs /usr/bin/python3 tools/budget/run; the deterministic test builds the Cortex-M4 image once (in
  # BUILD/budget-test-mcu) and runs it under QEMU, so it gets a long timeout.
  muitare_test(test_tools_budget SOURCES budget_run_test.cpp TIMEOUT 900)
  add_dependencies(test_tools_budget bench-budget)
endif()
