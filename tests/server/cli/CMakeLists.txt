# tests/server/cli: the pieces of the muitare-server process (options, ground truth, agent watch, meter).
muitare_test(test_server_cli
  SOURCES agent_watch_test.cpp ground_truth_test.cpp loop_timing_test.cpp server_options_test.cpp
    merge_judge_inputs_test.cpp
  LIBS muitare_server_cli)
