# Tests of shared/sensor/ (the VLP-16 codec and scan assembly).
muitare_test(test_sensor_vlp16 SOURCES vlp16_test.cpp vlp16_scan_assembler_test.cpp LIBS muitare_sensor)
