muitare_test(test_server_report SOURCES report_test.cpp merge_error_test.cpp LIBS muitare_report)
