bracelet_add_test(test_trace SOURCES test_trace.cpp LIBS bracelet_hostsim)
