muitare_test(test_server_report SOURCES report_test.cpp LIBS muitare_report)
