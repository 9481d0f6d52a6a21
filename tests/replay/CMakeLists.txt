bracelet_add_test(test_replay SOURCES test_replay.cpp LIBS bracelet_hostsim)
