bracelet_add_test(test_cli SOURCES test_cli.cpp LIBS bracelet_hostsim)
