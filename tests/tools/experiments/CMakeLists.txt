# Tests of tools/experiments (muitare-experiments): aggregation, bad options, resumability.
muitare_test(test_tools_experiments SOURCES experiments_test.cpp TIMEOUT 300)
