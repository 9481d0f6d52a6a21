bracelet_add_test(test_tag
  SOURCES test_tag_recording.cpp
  LIBS bracelet_hostsim bracelet_kernels)
