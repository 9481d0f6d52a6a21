bracelet_add_test(test_tag
  SOURCES test_tag_recording.cpp test_tag_ins.cpp test_tag_eval.cpp test_tag_walk.cpp
  LIBS bracelet_hostsim bracelet_kernels)
